"""The ``micobot`` command line: the only place where flags are parsed.

One module per group of commands; each registers its commands on the shared ``app``.
"""

from __future__ import annotations

from micobot.cli import (  # noqa: F401 - registration
    episodes,
    people,
    plan,
    robot,
    study,
    sweeps,
    tasks,
    training,
)
from micobot.cli.common import app

__all__ = ["app"]
