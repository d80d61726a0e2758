"""The fitting scripts under ``scripts/``, as the tests run and import them."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path
from types import ModuleType

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"


def assert_up_to_date(script: str) -> None:
    """``python scripts/<script> --check`` passes: what ships is what the lines give now."""
    out = subprocess.run(
        [sys.executable, str(SCRIPTS / script), "--check"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stdout + out.stderr


def script(name: str) -> ModuleType:
    """The script ``scripts/<name>.py`` as a module."""
    sys.path.insert(0, str(SCRIPTS))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(SCRIPTS))
