"""Q-functions: minus the expected seconds until an agent completes a step (paper Sec. IV-A).

``Q_H`` assumes a competent human (Appendix C): the step's stationary seconds plus the
walk from where the human stands, at 1.4 m/s. ``Q_R`` is a protocol; the prior here reads
the task's capability table, ``-(p * duration + (1 - p) * timeout)``, a learned model
(trained on simulated rollouts) plugs into the same protocol.

Every value is in seconds and at most zero.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from typing import Protocol, cast, runtime_checkable

import numpy as np

from micobot.agent import Agent
from micobot.task import Step
from micobot.taskcache import world_key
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


def cache_key(q: QFunction) -> Hashable | None:
    """What ``q``'s values are a pure function of, besides (state, step, sites): equal keys
    give equal values, in any episode of any process. ``None`` (a Q-function without a
    ``cache_key`` attribute, or one made from content that is not hashed) means its values
    are not shared beyond its own instance. The built-in keys begin with the Q-function's
    class, so that a subclass that changes the values never shares its base's.

    The planner's Q tables are shared between episodes under this key
    (:class:`~micobot.allocation.Allocator`).
    """
    key = getattr(q, "cache_key", None)
    return key if isinstance(key, Hashable) else None


def row_key(q: QFunction, step: Step) -> Hashable | None:
    """What ``q``'s values for ``step`` are a pure function of, besides (state, step,
    sites): ``q.row_key(step)`` when ``q`` has one, else :func:`cache_key`. A Q-function
    whose values for one step can stay the same while its ``cache_key`` changes (the robot's
    experience: an attempt at one step changes that step's values only) says so with a
    ``row_key`` method; a subclass that makes a step's values depend on more must override
    it. The planner shares each step's row of its tables under this key
    (:class:`~micobot.allocation.Allocator`).
    """
    method = getattr(q, "row_key", None)
    key = method(step) if callable(method) else cache_key(q)
    return key if isinstance(key, Hashable) else None


class HumanQ:
    """``Q_H = -(stationary seconds + metres walked / walking speed)``."""

    def __init__(self, world: World, speed_m_s: float | None = None) -> None:
        self.world = world
        self.speed = speed_m_s if speed_m_s is not None else world.task.human_speed_m_s
        task = world_key(world)
        self.cache_key = None if task is None else (type(self), task, self.speed)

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
        task = world_key(world)
        self.cache_key = None if task is None else (type(self), task, min_success)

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


PRIOR_STRENGTH = 2.0
"""How many attempts the capability table's success rate is worth against what the robot
sees in the episode (chosen on dev seeds: docs/robot-q.md)."""


class ExperiencedRobotQ:
    """The robot's Q corrected by what it has seen of its own attempts in this episode.

    The paper's Q_R is fixed: a robot that fails a step keeps the same estimate and tries
    again. Here each step's success probability is a Beta posterior whose prior is the
    capability table's ``p`` worth ``prior_strength`` attempts; every observed success or
    failure updates it. ``attempt`` is the seconds of one attempt that make the base Q (the
    prior's or a learned model's) consistent with ``p``: ``Q_base = -(p * attempt + (1 - p)
    * timeout)``.

    - A step the robot has only succeeded at keeps that one-attempt form, with the
      posterior in place of ``p``.
    - A step it has failed at is still to be done, and a robot that keeps it will try
      again. Its Q is then minus the expected seconds until it is done, retries included:
      ``-(attempt + (1 - p_post) / p_post * timeout)``.

    After a failure or two at a weak skill, Eq. 1 hands the step to the person, whom the
    robot then asks. The one-attempt form that the paper uses undercounts a step that needs
    retrying: its cost can never exceed ``timeout``, however often the robot fails.

    Args:
        base: The robot's Q before experience (:func:`micobot.robotq.robot_q`).
        timeout_s: What a failure costs (the task's timeout).
        prior_strength: How many attempts the capability table's ``p`` is worth.
    """

    def __init__(
        self, base: QFunction, timeout_s: float, prior_strength: float = PRIOR_STRENGTH
    ) -> None:
        if not prior_strength > 0:
            raise ValueError(f"prior_strength must be positive, got {prior_strength}")
        self.base, self.timeout, self.prior_strength = base, timeout_s, prior_strength
        self.reset()

    def reset(self) -> None:
        """Forget the episode's attempts."""
        self.attempts: dict[int, tuple[int, int]] = {}  # step -> (successes, failures)
        self.version = 0  # bumped on every observation: callers cache by it

    @property
    def cache_key(self) -> Hashable | None:
        """The base's key, the prior and this episode's attempts: two episodes that have
        seen the same attempts have the same values, and no others do."""
        base = cache_key(self.base)
        if base is None:
            return None
        attempts = tuple(sorted(self.attempts.items()))
        return cast(Hashable, (type(self), base, self.timeout, self.prior_strength, attempts))

    def row_key(self, step: Step) -> Hashable | None:
        """The base's key, the prior and this episode's attempts at ``step`` alone: a
        step's values depend on nothing else the robot has seen."""
        base = cache_key(self.base)
        if base is None:
            return None
        attempts = self.attempts.get(step.index)
        key = (type(self), base, self.timeout, self.prior_strength, step.index, attempts)
        return cast(Hashable, key)

    def observe(self, step: Step, succeeded: bool) -> None:
        """One attempt of ``step`` by the robot, and how it went."""
        wins, losses = self.attempts.get(step.index, (0, 0))
        self.attempts[step.index] = (wins + succeeded, losses + (not succeeded))
        self.version += 1

    def success(self, step: Step) -> float:
        """The posterior mean of the robot's success at ``step``."""
        p = step.robot.success
        wins, losses = self.attempts.get(step.index, (0, 0))
        return (p * self.prior_strength + wins) / (self.prior_strength + wins + losses)

    def values(self, state: WorldState, step: Step, sites: Sequence[str]) -> np.ndarray:
        q = self.base.values(state, step, sites)
        p = step.robot.success
        if step.index not in self.attempts or p <= 0.0:
            return q
        attempt = np.maximum((-q - (1.0 - p) * self.timeout) / p, 0.0)
        p_now = self.success(step)
        if self.attempts[step.index][1] == 0:
            return np.asarray(np.minimum(-(p_now * attempt + (1.0 - p_now) * self.timeout), 0.0))
        return np.asarray(-(attempt + (1.0 - p_now) / p_now * self.timeout))

    def feasible(self, state: WorldState, step: Step) -> bool:
        return self.base.feasible(state, step)
