"""Small trained models on disk: a JSON schema beside an ``.npz`` of arrays, never pickle.

The robot's learned Q-function (:mod:`micobot.robotq`) and the RL baseline's policy
(:mod:`micobot.rl`) are both stored this way. Reading checks the format tag, and any
problem is an error of the caller's type naming the file and how to retrain.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from micobot.errors import MicobotError

T = TypeVar("T")


def read_schema(
    path: Path, fmt: str, what: str, retrain: str, error: type[MicobotError]
) -> dict[str, Any]:
    """The JSON schema at ``path``, which must carry ``"format": fmt``.

    Raises:
        error: when the file is missing, unreadable, or of another format.
    """
    try:
        schema = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise error(f"{path}: cannot read the {what}'s schema ({exc}); {retrain}") from None
    if not isinstance(schema, dict) or schema.get("format") != fmt:
        raise error(f"{path}: not a micobot {what} ({fmt}); {retrain}")
    return schema


def read_arrays(
    path: Path,
    build: Callable[[dict[str, np.ndarray]], T],
    what: str,
    retrain: str,
    error: type[MicobotError],
) -> T:
    """``build(arrays)`` for the arrays of the ``.npz`` at ``path`` (read without pickle).

    ``build`` raises ``KeyError`` or ``ValueError`` for arrays that do not fit.

    Raises:
        error: when the file is missing or corrupt, or ``build`` rejects its arrays.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: np.asarray(data[k]) for k in data.files}
        return build(arrays)
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise error(f"{path}: cannot read the {what}'s weights ({exc}); {retrain}") from None
