"""The packages' public surfaces: every name in ``__all__`` is there, imported on first use."""

from __future__ import annotations

import importlib

import pytest


@pytest.mark.parametrize("package", ["micobot", "micobot.program"])
def test_every_public_name_is_the_object_its_module_defines(package):
    module = importlib.import_module(package)
    lazy = {name: mod for mod, names in module._EXPORTS.items() for name in names}
    assert sorted(lazy) == sorted(name for name in module.__all__ if name != "__version__")
    for name in module.__all__:
        value = getattr(module, name)
        if name in lazy:
            assert value is getattr(importlib.import_module(lazy[name]), name), name
    assert set(module.__all__) <= set(dir(module))


@pytest.mark.parametrize("package", ["micobot", "micobot.program"])
def test_an_unknown_name_is_an_attribute_error(package):
    module = importlib.import_module(package)
    with pytest.raises(AttributeError, match="has no attribute 'Sandboxx'"):
        module.Sandboxx  # noqa: B018


def test_a_submodule_still_imports_by_from_import():
    from micobot import bench

    assert bench.__name__ == "micobot.bench"
