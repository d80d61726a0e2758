"""Meta-planner programs: the allow-list they must pass and the sandbox they run in."""

from __future__ import annotations

from micobot.errors import ProgramRejected
from micobot.program.allowlist import ALLOWED_BUILTINS, ALLOWED_METHODS, check_program
from micobot.program.plaindata import MAX_DATA_DEPTH, PlainData, Scalar
from micobot.program.sandbox import Call, ProgramFault, Sandbox

__all__ = [
    "ALLOWED_BUILTINS",
    "ALLOWED_METHODS",
    "MAX_DATA_DEPTH",
    "Call",
    "PlainData",
    "ProgramFault",
    "ProgramRejected",
    "Sandbox",
    "Scalar",
    "check_program",
]
