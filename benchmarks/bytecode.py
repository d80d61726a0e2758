"""The byte code of the code a benchmark times, written before it is timed.

Python reads a module's byte code (``__pycache__``) even where ``PYTHONDONTWRITEBYTECODE``
keeps it from writing any, as it does on the project's machine: there every fresh
interpreter compiled every module of a source checkout again, and a timed run counted it
(a sandbox worker's start, 112 against 74 ms; issue 19). An install has its byte code (pip
writes it), so the benchmarks time what a user runs. This module imports nothing of
micobot: ``benchmarks/sandbox.py`` imports it, and a spawned worker reruns that script's
imports.
"""

from __future__ import annotations

import compileall
from functools import cache
from pathlib import Path


@cache
def byte_compiled(src: Path) -> Path:
    """``src``, its modules' byte code written (once per benchmark run)."""
    compileall.compile_dir(src, quiet=1)
    return src
