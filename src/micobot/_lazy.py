"""Lazy re-exports for a package ``__init__`` (PEP 562): a name is imported on first use.

The sandbox's worker imports ``micobot`` and ``micobot.program`` on its way to
``micobot.program.worker``; with their names imported lazily it loads no numpy, pydantic
or yaml (docs/performance.md).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, MutableMapping


def lazy_exports(
    namespace: MutableMapping[str, object], exports: Mapping[str, tuple[str, ...]]
) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """A package's ``__getattr__`` and ``__dir__`` for ``exports`` (module: names), which
    import a name from its module on first use and keep it in ``namespace``."""
    module_of = {name: module for module, names in exports.items() for name in names}
    package = str(namespace.get("__name__", "?"))

    def getattr_(name: str) -> object:
        module = module_of.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value  # later lookups find it without coming here
        return value

    def dir_() -> list[str]:
        return sorted(set(namespace) | set(module_of))

    return getattr_, dir_
