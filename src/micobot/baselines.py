"""Baselines and ablations to compare MICoBot with, on the same simulated people.

Each method is a factory: given a task, the simulated person's profile and a sandbox, it
returns the robot's policy and the profile the person plays with (the R-init ablation
silences the person's initiative). Methods that need other parts of the system (the LLM
allocator, the RL policy) are not here yet.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from micobot.dialog.acts import RobotAct
from micobot.dialog.phrasing import choose, describe_steps, fill, templates
from micobot.program.metaplanner import ProgramRunner
from micobot.qfunctions import PriorRobotQ
from micobot.sim.collaboration import Observation, RobotAction
from micobot.sim.humans import HumanProfile
from micobot.sim.policies import AskForHelpPolicy, MicobotPolicy, RobotPolicy
from micobot.task import Task
from micobot.world import World


class RandomPolicy:
    """The paper's random agent: each turn, either agent for the next step, with probability 0.5."""

    def __init__(self, task: Task) -> None:
        self.task = task
        self._rng = np.random.default_rng(0)

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        self._rng = rng

    def act(self, observation: Observation) -> RobotAction:
        nxt = observation.next_step
        if nxt >= len(self.task.steps):
            return RobotAction.wait()
        if self._rng.random() < 0.5:
            return RobotAction.do(nxt)
        text = fill(
            choose(templates("robot")["ask_for_human_help"], self._rng),
            steps=describe_steps(self.task, (nxt,), self._rng),
        )
        return RobotAction.say(RobotAct.ASK_FOR_HELP, text, human_steps=(nxt,))

    def annotations(self) -> dict[str, object]:
        return {}


Factory = Callable[[Task, HumanProfile, ProgramRunner], tuple[RobotPolicy, HumanProfile]]


def _micobot(**options: object) -> Factory:
    def make(
        task: Task, profile: HumanProfile, box: ProgramRunner
    ) -> tuple[RobotPolicy, HumanProfile]:
        return MicobotPolicy(task, runner=box, **options), profile  # type: ignore[arg-type]

    return make


def _oracle(
    task: Task, profile: HumanProfile, box: ProgramRunner
) -> tuple[RobotPolicy, HumanProfile]:
    """Knows the person's true p_help and the robot's true success rates."""
    policy = MicobotPolicy(
        task, runner=box, q_robot=PriorRobotQ(World(task)), fixed_p_help=max(0.02, profile.p_help)
    )
    return policy, profile


def _r_init(
    task: Task, profile: HumanProfile, box: ProgramRunner
) -> tuple[RobotPolicy, HumanProfile]:
    """Only the robot initiates: the person never volunteers, asks or proposes."""
    return MicobotPolicy(task, runner=box, initiative="robot"), replace(profile, initiative=0.0)


METHODS: dict[str, Factory] = {
    "micobot": _micobot(),
    "ask": lambda task, profile, box: (AskForHelpPolicy(task), profile),
    "random": lambda task, profile, box: (RandomPolicy(task), profile),
    "oracle": _oracle,
    "r-init": _r_init,
    "h-init": _micobot(initiative="human"),
    "no-p-help": _micobot(fixed_p_help=0.5),
    "no-hierarchy": _micobot(hierarchy=False),
}
"""Every method :mod:`micobot.bench` can run, by name."""
