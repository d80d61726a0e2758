"""Small trained models on disk: a JSON schema beside an ``.npz`` of arrays, never pickle.

The robot's learned Q-function (:mod:`micobot.robotq`) and the RL baseline's policy
(:mod:`micobot.rl`) are both stored this way. Reading checks the format tag, and any
problem is an error of the caller's type naming the file and how to retrain.

A process reads each file once (issue 19: every episode built its robot by reading the
model again): what was read is kept by the file's resolved path, size and modification
time, so a file rewritten by ``micobot train-qr`` in the same process is read anew. A
schema is handed out as a copy, arrays read-only; a model that a process shares whole (the
robot's Q model, the RL actor) holds its schema :func:`frozen`.
"""

from __future__ import annotations

import copy
import json
import os
import zipfile
from collections.abc import Callable
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any, NoReturn, TypeVar

import numpy as np

from micobot.errors import MicobotError
from micobot.taskcache import BoundedCache

T = TypeVar("T")

_SCHEMAS: BoundedCache[Any] = BoundedCache(64)
_ARRAYS: BoundedCache[dict[str, np.ndarray]] = BoundedCache(64)


def file_key(path: Path) -> tuple[str, int, int, int, int]:
    """The file as it is now: its absolute path, device, inode, size and modification time
    (a key for what was made from it; raises ``OSError`` when it cannot be seen).

    The device and inode say which file it is, so the path is not resolved: resolving took
    a system call per folder of the path, and every episode's robot asks (issue 19)."""
    st = os.stat(path)
    return (os.path.abspath(path), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)


@cache
def models_root() -> Path:
    """The folder of the models shipped with the package (``micobot/models``), found once:
    every episode's robot looks for its task's model there."""
    return Path(str(resources.files("micobot") / "models"))


class FrozenDict(dict[str, Any]):
    """A dict that refuses every change: a schema shared by every reader in a process.

    It is still a ``dict`` to ``json`` and to readers; copy it (``dict(schema)``) to change.
    """

    def _refuse(self, *args: object, **kwargs: object) -> NoReturn:
        raise TypeError("a shared model schema cannot be changed; change a copy: dict(schema)")

    __setitem__ = __delitem__ = update = pop = popitem = setdefault = clear = _refuse
    __ior__ = _refuse

    def __reduce__(self) -> tuple[type[FrozenDict], tuple[dict[str, Any]]]:
        return type(self), (dict(self),)  # pickled and copied without a refused __setitem__


def frozen(value: Any) -> Any:
    """``value`` (a schema, as JSON gives it) with every dict frozen and every list a tuple:
    the same JSON, which no reader can change."""
    if isinstance(value, dict):
        return FrozenDict({k: frozen(v) for k, v in value.items()})
    if isinstance(value, list):
        return tuple(frozen(v) for v in value)
    return value


def _read_json(path: Path) -> Any:
    return json.loads(path.read_text(encoding="utf-8"))


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: np.array(data[k]) for k in data.files}
    for a in arrays.values():
        a.setflags(write=False)  # shared by every reader in this process
    return arrays


def read_schema(
    path: Path, fmt: str, what: str, retrain: str, error: type[MicobotError]
) -> dict[str, Any]:
    """The JSON schema at ``path``, which must carry ``"format": fmt``.

    Raises:
        error: when the file is missing, unreadable, or of another format.
    """
    try:
        schema = copy.deepcopy(_SCHEMAS.get(file_key(path), lambda: _read_json(path)))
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
        arrays = dict(_ARRAYS.get(file_key(path), lambda: _read_npz(path)))
        return build(arrays)
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise error(f"{path}: cannot read the {what}'s weights ({exc}); {retrain}") from None
