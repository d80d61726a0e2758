"""``python -m micobot`` and the ``micobot`` command (its entry point is :func:`main`).

The command line is imported inside :func:`main`, not at the top: a sandbox worker is
started with ``spawn``, which runs the parent's main script again in the child, and the
console script's only import is then this light module, not the whole command line
(typer, rich and everything the commands import; about 34 MB of a worker's 50).

The collector is off while the command line is imported, and what the import made is
frozen (``gc.freeze``): the modules, classes, compiled patterns and tables live as long as
the process, and the collections that walked them again and again as they were made were
55 to 110 ms of ``micobot run``'s start (issue 19). Later collections skip them too, and a
worker forked from this process (``micobot bench``) inherits them frozen. When the command
is done, everything is frozen again before the interpreter shuts down, so that its last
collection does not walk every object of the process (a sweep unfreezes the heap once its
pool has forked, and that collection was about 75 ms of ``micobot bench``'s end): the
memory goes with the process. Files the commands write are closed by them, not by a
collection.
"""

from __future__ import annotations

import gc


def main() -> None:
    gc.disable()
    try:
        from micobot.cli import app
    finally:
        gc.freeze()
        gc.enable()

    try:
        app(prog_name="micobot")  # not "python -m micobot": the help and errors name the command
    finally:
        gc.freeze()  # the process ends here: its shutdown's collection need not walk it all


if __name__ == "__main__":
    main()
