"""A sweep's folder: one writer at a time (its lock file).

Two ``micobot bench`` processes appending to one ``episodes.jsonl`` wrote duplicates and
wrong tables. The writer holds an exclusive ``flock`` on ``FOLDER/.lock`` for the whole
run; a second writer is refused at once with a message naming the holder. The kernel
drops the lock when the holder ends, however it ends (``kill -9`` included), so a stale
lock file never blocks a rerun.

Limits, honestly: ``flock`` is advisory and POSIX-only (on Windows the lock is not taken),
and on some network file systems it is local to each machine.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from types import TracebackType
from typing import IO

from micobot.errors import SweepLocked

__all__ = ["LOCK", "SweepLock"]

LOCK = ".lock"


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
