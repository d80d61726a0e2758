"""Meta-planner programs: the allow-list they must pass and the sandbox they run in."""

from __future__ import annotations

from typing import TYPE_CHECKING

from micobot._lazy import lazy_exports

if TYPE_CHECKING:
    from micobot.errors import ProgramFault, ProgramRejected
    from micobot.program.allowlist import ALLOWED_BUILTINS, ALLOWED_METHODS, check_program
    from micobot.program.plaindata import MAX_DATA_DEPTH, PlainData, Scalar
    from micobot.program.sandbox import Call, Sandbox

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

# Imported on first use (PEP 562), as in ``micobot/__init__.py``: the sandbox's worker
# imports this package on its way to ``micobot.program.worker`` and needs none of the
# parent's side (``sandbox``).
_EXPORTS: dict[str, tuple[str, ...]] = {
    "micobot.errors": ("ProgramFault", "ProgramRejected"),
    "micobot.program.allowlist": ("ALLOWED_BUILTINS", "ALLOWED_METHODS", "check_program"),
    "micobot.program.plaindata": ("MAX_DATA_DEPTH", "PlainData", "Scalar"),
    "micobot.program.sandbox": ("Call", "Sandbox"),
}
if not TYPE_CHECKING:  # hidden from type checkers, which would otherwise accept any name
    __getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
