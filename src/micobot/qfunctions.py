"""Q-functions: minus the expected seconds until an agent completes a step (paper Sec. IV-A).

``Q_H`` assumes a competent human (Appendix C): the step's stationary seconds plus the
walk from where the human stands, at 1.4 m/s. ``Q_R`` is a protocol; the prior here reads
the task's capability table, ``-(p * duration + (1 - p) * timeout)``, a learned model
(trained on simulated rollouts) plugs into the same protocol.

Every value is in seconds and at most zero.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from micobot.agent import Agent
from micobot.task import Step
from micobot.world import World, WorldState


@runtime_checkable
class QFunction(Protocol):
    """``Q(s, a)`` for one agent, evaluated for that agent standing at several sites."""

    def values(self, state: WorldState, step: Step, sites: Sequence[str]) -> np.ndarray:
        """Q of performing ``step`` in ``state`` with the agent at each of ``sites``.

        The agent's own position in ``state`` is ignored in favour of ``sites``, so that
        the planner can ask about every place the agent might stand in one call.
        """
        ...

    def feasible(self, state: WorldState, step: Step) -> bool:
        """Whether the agent can do ``step`` at all; ``False`` is a hard constraint."""
        ...


class HumanQ:
    """``Q_H = -(stationary seconds + metres walked / walking speed)``."""

    def __init__(self, world: World, speed_m_s: float | None = None) -> None:
        self.world = world
        self.speed = speed_m_s if speed_m_s is not None else world.task.human_speed_m_s

    def values(self, state: WorldState, step: Step, sites: Sequence[str]) -> np.ndarray:
        walk = self.world.travel(state, step.primitive, sites) / self.speed
        return np.asarray(-(step.human_s + walk), dtype=float)

    def feasible(self, state: WorldState, step: Step) -> bool:
        return True


class PriorRobotQ:
    """The robot's Q from the task's capability table, before any learning.

    One attempt takes the drive there plus the manipulation time and succeeds with
    probability ``p``; a failure costs the task's timeout:
    ``Q_R = -(p * (drive + manipulation) + (1 - p) * timeout)``.

    Args:
        world: The forward model (for routes and distances).
        min_success: A step whose success probability is at most this is infeasible
            for the robot (a hard "not R" constraint).
    """

    def __init__(self, world: World, min_success: float = 0.0) -> None:
        self.world = world
        self.min_success = min_success
        self.speed = world.task.robot_speed_m_s
        self.timeout = world.task.timeout_s

    def values(self, state: WorldState, step: Step, sites: Sequence[str]) -> np.ndarray:
        p = step.robot.success
        attempt = (
            step.robot.duration_s + self.world.travel(state, step.primitive, sites) / self.speed
        )
        return np.asarray(-(p * attempt + (1.0 - p) * self.timeout), dtype=float)

    def feasible(self, state: WorldState, step: Step) -> bool:
        return step.robot.success > self.min_success


def q_value(q: QFunction, state: WorldState, step: Step, agent: Agent) -> float:
    """Q of ``step`` for ``agent`` standing where ``state`` puts it."""
    return float(q.values(state, step, [state.at(agent)])[0])
