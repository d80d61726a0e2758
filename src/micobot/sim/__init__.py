"""The collaborative simulation: the apartment grid, simulated humans, episodes, and the
Gymnasium environments.

The robot is not here: a policy (:mod:`micobot.robot`, :mod:`micobot.baselines`) meets
:class:`~micobot.interaction.RobotPolicy`, which is all the simulation knows of it.

Names are imported on first use (PEP 562): an episode that neither renders nor runs the RL
environment never imports Gymnasium, Minigrid or the renderer (issue 19). The environments'
ids are registered when Gymnasium was imported first, and by :mod:`micobot.sim.env` and
:mod:`micobot.sim.rlenv` themselves (:mod:`micobot.sim.registry`).
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from micobot._lazy import lazy_exports
from micobot.sim.registry import (
    ALLOCATOR_ENV_IDS,
    ENV_IDS,
    register_allocator_envs,
    register_envs,
)

if TYPE_CHECKING:
    from micobot.interaction import Termination
    from micobot.sim.collaboration import Collaboration
    from micobot.sim.env import CollabEnv
    from micobot.sim.humans import HumanProfile, Mood, OfflineHuman
    from micobot.sim.layout import GridLayout, layout_task
    from micobot.sim.rlenv import AllocatorEnv
    from micobot.sim.runner import EpisodeResult, run_episode

if "gymnasium" in sys.modules:  # cheap then: register, as `import micobot.sim` always did
    register_envs()
    register_allocator_envs()

_EXPORTS = {
    "micobot.interaction": ("Termination",),
    "micobot.sim.collaboration": ("Collaboration",),
    "micobot.sim.env": ("CollabEnv",),
    "micobot.sim.humans": ("HumanProfile", "Mood", "OfflineHuman"),
    "micobot.sim.layout": ("GridLayout", "layout_task"),
    "micobot.sim.rlenv": ("AllocatorEnv",),
    "micobot.sim.runner": ("EpisodeResult", "run_episode"),
}
if not TYPE_CHECKING:  # hidden from type checkers, which would otherwise accept any name
    __getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)

__all__ = [
    "ALLOCATOR_ENV_IDS",
    "ENV_IDS",
    "AllocatorEnv",
    "CollabEnv",
    "Collaboration",
    "EpisodeResult",
    "GridLayout",
    "HumanProfile",
    "Mood",
    "OfflineHuman",
    "Termination",
    "layout_task",
    "register_allocator_envs",
    "register_envs",
    "run_episode",
]
