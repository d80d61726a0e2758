"""``python -m micobot`` and the ``micobot`` command (its entry point is :func:`main`).

The command line is imported inside :func:`main`, not at the top: a sandbox worker is
started with ``spawn``, which runs the parent's main script again in the child, and the
console script's only import is then this light module, not the whole command line
(typer, rich and everything the commands import; about 34 MB of a worker's 50).
"""

from __future__ import annotations


def main() -> None:
    from micobot.cli import app

    app(prog_name="micobot")  # not "python -m micobot": the help and errors name the command


if __name__ == "__main__":
    main()
