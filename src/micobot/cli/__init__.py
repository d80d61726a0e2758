"""The ``micobot`` command line: the only place where flags are parsed.

One module per group of commands; each registers its commands on the shared ``app``.
"""

from __future__ import annotations

from micobot.cli import episodes, people, plan, sweeps, tasks, training  # noqa: F401 - registration
from micobot.cli.common import app

__all__ = ["app"]
