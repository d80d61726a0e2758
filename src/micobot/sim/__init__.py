"""The collaborative simulation: the apartment grid, simulated humans, episodes."""

from __future__ import annotations

from micobot.sim.collaboration import (
    Collaboration,
    HumanTurn,
    HumanView,
    Observation,
    RobotAction,
    SimulatedHuman,
    Termination,
)
from micobot.sim.humans import HumanProfile, Mood, OfflineHuman
from micobot.sim.layout import GridLayout, LayoutError, layout_task
from micobot.sim.policies import AskForHelpPolicy, MicobotPolicy, RobotPolicy
from micobot.sim.runner import EpisodeResult, run_episode

__all__ = [
    "AskForHelpPolicy",
    "Collaboration",
    "EpisodeResult",
    "GridLayout",
    "HumanProfile",
    "HumanTurn",
    "HumanView",
    "LayoutError",
    "MicobotPolicy",
    "Mood",
    "Observation",
    "OfflineHuman",
    "RobotAction",
    "RobotPolicy",
    "SimulatedHuman",
    "Termination",
    "layout_task",
    "run_episode",
]

from micobot.sim.env import ENV_IDS, CollabEnv, register_envs
from micobot.sim.rlenv import ALLOCATOR_ENV_IDS, AllocatorEnv, register_allocator_envs

register_envs()
register_allocator_envs()
__all__ += [
    "ALLOCATOR_ENV_IDS",
    "ENV_IDS",
    "AllocatorEnv",
    "CollabEnv",
    "register_allocator_envs",
    "register_envs",
]
