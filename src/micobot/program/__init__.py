"""Meta-planner programs: the allow-list they must pass and the sandbox they run in."""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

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
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}

if not TYPE_CHECKING:  # hidden from type checkers, which would otherwise accept any name

    def __getattr__(name: str) -> object:
        module = _MODULE_OF.get(name)
        if module is None:
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        globals()[name] = value  # later lookups find it without coming here
        return value

    def __dir__() -> list[str]:
        return sorted(set(globals()) | set(__all__))
