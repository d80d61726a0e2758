"""The collaborative simulation: the apartment grid, simulated humans, episodes, and the
Gymnasium environments (registered when this package is imported).

The robot is not here: a policy (:mod:`micobot.robot`, :mod:`micobot.baselines`) meets
:class:`~micobot.interaction.RobotPolicy`, which is all the simulation knows of it.
"""

from __future__ import annotations

from micobot.interaction import Termination
from micobot.sim.collaboration import Collaboration
from micobot.sim.env import ENV_IDS, CollabEnv, register_envs
from micobot.sim.humans import HumanProfile, Mood, OfflineHuman
from micobot.sim.layout import GridLayout, layout_task
from micobot.sim.rlenv import ALLOCATOR_ENV_IDS, AllocatorEnv, register_allocator_envs
from micobot.sim.runner import EpisodeResult, run_episode

register_envs()
register_allocator_envs()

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
