"""``python -m micobot``: the same as the ``micobot`` command."""

from micobot.cli import app

app()
