"""YAML data as micobot reads it: prompts, templates, phrases, profiles and settings.

One loader for every YAML file but the task files: PyYAML's safe loader in libyaml's C
implementation where PyYAML was built with it (the wheels are), else the pure-Python one.
Both construct the same data from the same text (``tests/test_yamldata.py`` holds them to
it on every YAML file the package ships); the C one reads the person's phrase bank in about
2 ms instead of 35 (issue 19). Task files keep their own hardened loader
(:mod:`micobot.taskfile`: limits on depth and digits, YAML 1.2 booleans, line numbers for
every field): the pure-Python one composes and checks them, and their data is then read with
that loader's constructors over libyaml's parser.
"""

from __future__ import annotations

from importlib import resources
from typing import Any

import yaml

__all__ = ["LOADER", "load_yaml", "package_yaml"]

LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
"""A safe loader: libyaml's when PyYAML has it."""


def load_yaml(text: str) -> Any:
    """The data of the YAML document ``text``, as ``yaml.safe_load`` constructs it.

    Raises:
        yaml.YAMLError: for text that is not YAML (with a line and column, from either
            loader).
    """
    return yaml.load(text, Loader=LOADER)  # a safe loader, either way


def package_yaml(package: str, *path: str) -> Any:
    """The data of the YAML file ``path`` (parts below the package) shipped in ``package``."""
    return load_yaml(resources.files(package).joinpath(*path).read_text(encoding="utf-8"))
