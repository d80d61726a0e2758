"""A sweep's folder: one writer at a time (its lock file), and what made it (its manifest).

Two ``micobot bench`` processes appending to one ``episodes.jsonl`` wrote duplicates and
wrong tables. The writer holds an exclusive ``flock`` on ``FOLDER/.lock`` for the whole
run; a second writer is refused at once with a message naming the holder. The kernel
drops the lock when the holder ends, however it ends (``kill -9`` included), so a stale
lock file never blocks a rerun.

``manifest.json`` says what each run over the folder measured: its command and settings,
micobot's version and git commit (where the code is a git checkout), the person models'
versions and hashes, each task's content hash, the engine and model, and the date. One
entry is added per run, so a folder resumed after a change shows both.

Limits, honestly: ``flock`` is advisory and POSIX-only (on Windows the lock is not taken),
and on some network file systems it is local to each machine.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from functools import cache
from importlib import metadata
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from micobot.errors import SweepLocked

__all__ = ["LOCK", "MANIFEST", "SweepLock", "code_version", "models_sha256", "record_run"]

LOCK = ".lock"
MANIFEST = "manifest.json"


@cache
def code_version() -> str:
    """micobot's version, as installed."""
    try:
        return metadata.version("micobot")
    except metadata.PackageNotFoundError:
        return "unknown"


@cache
def git_commit() -> str | None:
    """The git commit of the code that runs (``+dirty`` with uncommitted changes), or
    ``None`` when it is not a git checkout or git is missing."""
    source = Path(__file__).resolve().parents[3]
    if not (source / ".git").exists():
        return None
    try:
        head = subprocess.run(
            ["git", "-C", str(source), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(source), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return head + ("+dirty" if dirty else "")


def models_sha256(folders: Sequence[Path]) -> str:
    """One SHA-256 over the files of the given model folders (their names and bytes)."""
    digest = hashlib.sha256()
    for folder in folders:
        for path in sorted(p for p in folder.iterdir() if p.is_file()) if folder.is_dir() else []:
            digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def record_run(folder: Path, jobs: Sequence[Any], given: dict[str, Any], settings: Any) -> None:
    """Add this run's entry to ``folder/manifest.json`` (written whole, atomically).

    Args:
        folder: The sweep's folder (its lock held).
        jobs: The run's jobs (:class:`~micobot.bench.sweep.Job`).
        given: What the front end knows (``command``, ``settings``).
        settings: The language model's settings, if any (the API key is never written).
    """
    path = folder / MANIFEST
    try:
        runs = json.loads(path.read_text(encoding="utf-8")).get("runs", [])
    except (OSError, ValueError, AttributeError):
        runs = []
    entry: dict[str, Any] = {
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "command": given.get("command", ["micobot", *sys.argv[1:]]),
        "settings": given.get("settings", {}),
        "micobot": code_version(),
        "git_commit": git_commit(),
        "python": sys.version.split()[0],
        "tasks": {j.task: j.task_sha256 for j in jobs},
        "people": {j.people: {"person": j.person, "sha256": j.person_sha256} for j in jobs},
        "engines": sorted({j.engine for j in jobs}),
        "model": settings.model if settings is not None else None,
        "base_url": settings.base_url if settings is not None else None,
        "qr": sorted({j.qr for j in jobs}),
        "rl_policy": sorted({j.rl_policy for j in jobs}),
        "models_sha256": sorted({j.models_sha256 for j in jobs if j.models_sha256}),
        "episodes": len(jobs),
    }
    runs.append(entry)
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            json.dump({"runs": runs}, handle, indent=2)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class SweepLock:
    """Hold ``folder``'s writer lock inside a ``with`` block.

    Raises:
        SweepLocked: on entering, when another process holds it.
    """

    def __init__(self, folder: Path) -> None:
        self.path = folder / LOCK
        self._handle: IO[str] | None = None

    def __enter__(self) -> SweepLock:
        try:
            import fcntl
        except ImportError:  # not POSIX: no lock (see the module's limits)
            return self
        self.path.parent.mkdir(parents=True, exist_ok=True)
        handle = self.path.open("a+", encoding="utf-8")
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            handle.close()
            raise SweepLocked(
                f"{self.path.parent}: another sweep is writing this folder ({holder}); "
                "wait for it to finish, or give another --out"
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"pid {os.getpid()}\n")
        handle.flush()
        self._handle = handle
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._handle is not None:
            with contextlib.suppress(OSError):
                self._handle.truncate(0)
            self._handle.close()  # closing the file releases the lock
            self._handle = None
