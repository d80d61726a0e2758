"""Child processes that die with their parent, even when the parent is killed with SIGKILL.

A ``kill -9`` gives the parent no chance to stop its children: a sweep's pool workers then
wait for work on a queue that never closes (they hold its other end themselves), and each
keeps its sandbox worker alive, for ever. :func:`die_with_parent` is called first thing in
such a child: a daemon thread watches the parent's process id, and when the child has
been handed to another parent (its own died), it ends the child at once.

This module imports the standard library only: the sandbox worker imports it.
"""

from __future__ import annotations

import os
import threading
import time

__all__ = ["POLL_S", "die_with_parent"]

POLL_S = 0.5
"""How often the parent's id is looked at: an orphan lives at most about this long."""


def die_with_parent(parent: int | None = None, *, poll_s: float = POLL_S) -> None:
    """End this process (``os._exit``) soon after ``parent`` (the current parent by
    default) is gone. Returns at once; the watching is done by a daemon thread.

    Portable where ``os.getppid`` is (a process whose parent dies is re-parented, so its
    parent's id changes); it needs no ``prctl``, which would also fire when the thread that
    started the child ends, not only the process.
    """
    watched = os.getppid() if parent is None else parent

    def watch() -> None:
        while True:
            time.sleep(poll_s)
            if os.getppid() != watched:
                os._exit(70)  # EX_SOFTWARE: nobody is left to report to

    if os.getppid() != watched:  # already orphaned before the watch began
        os._exit(70)
    threading.Thread(target=watch, name="micobot-die-with-parent", daemon=True).start()
