"""Baselines and ablations to compare MICoBot with, on the same simulated people.

Each method is a factory: given a task, the simulated person's profile, a sandbox and
the language engines, it returns the robot's policy and the profile the person plays with
(the R-init ablation silences the person's initiative). MICoBot and its ablations take
their language parts from the engines (offline by default); ``llm`` is the pure-LLM
allocator and needs a language model; ``rl`` is the paper's hierarchical RL baseline,
run from the policy trained with ``micobot train-rl`` that ships with the task (see
:mod:`micobot.rl`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from micobot.agent import Agent
from micobot.allocation import human_run
from micobot.dialog.acts import RobotAct
from micobot.dialog.phrasing import choose, describe_steps, fill, templates
from micobot.engines import Engines
from micobot.errors import LanguageModelError
from micobot.executors import Outcome, PhysicalExecutor, Status
from micobot.llm.allocator import LLMAllocator
from micobot.program.metaplanner import ProgramRunner
from micobot.qfunctions import PriorRobotQ
from micobot.sim.collaboration import Observation, RobotAction
from micobot.sim.humans import HumanProfile
from micobot.sim.policies import AskForHelpPolicy, MicobotPolicy, RobotPolicy
from micobot.task import Step, Task
from micobot.world import World


class FixedAllocationPolicy:
    """Follows an allocation it draws itself: does its steps, asks plainly for the others.

    ``human_step(step, rng)`` says whether a step is the human's. It is drawn once per step
    (RECB: with MICoBot's human share ``p_c``; B2: the steps the robot cannot do), or anew
    every turn with ``redraw`` (the paper's random agent: either agent, 50% each).
    """

    def __init__(
        self,
        task: Task,
        human_step: Callable[[int, np.random.Generator], bool],
        *,
        redraw: bool = False,
    ) -> None:
        self.task, self.human_step, self.redraw = task, human_step, redraw
        self._rng = np.random.default_rng(0)
        self._mine: dict[int, bool] = {}

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        self._rng, self._mine = rng, {}

    def act(self, observation: Observation) -> RobotAction:
        nxt = observation.next_step
        if nxt >= len(self.task.steps):
            return RobotAction.wait()
        if self.redraw or nxt not in self._mine:
            self._mine[nxt] = not self.human_step(nxt, self._rng)
        if self._mine[nxt]:
            return RobotAction.do(nxt)
        text = fill(
            choose(templates("robot")["ask_for_human_help"], self._rng),
            steps=describe_steps(self.task, (nxt,), self._rng),
        )
        return RobotAction.say(RobotAct.ASK_FOR_HELP, text, human_steps=(nxt,))

    def annotations(self) -> dict[str, object]:
        return {}


class PerfectSkills:
    """Oracle robot primitives: every step the robot can do at all succeeds; a step it cannot
    do still fails. (Read this way, RECB can fail, as the paper reports; it cannot if every
    primitive always succeeded.)"""

    def __init__(self, task: Task) -> None:
        self.timeout = task.timeout_s

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def execute(self, step: Step, travel_s: float) -> Outcome:
        if step.robot.success > 0:
            return Outcome(Status.SUCCESS, travel_s + step.robot.duration_s)
        return Outcome(Status.FAILURE, self.timeout)


@dataclass(frozen=True)
class Setup:
    """What a method puts in place for one episode."""

    policy: RobotPolicy
    profile: HumanProfile
    robot: PhysicalExecutor | None = None  # None: the simulator's skills


Factory = Callable[[Task, HumanProfile, ProgramRunner, float, Engines], Setup]


class LLMAllocationPolicy:
    """The pure-LLM baseline: each turn a language model allocates the remaining steps
    (:class:`~micobot.llm.allocator.LLMAllocator`); the robot does the next step if it is
    R's, and otherwise asks plainly for the human's run of steps within its abstract step.

    A turn the model gives no valid allocation keeps the previous one; with none, the
    robot takes every step it can do (counted as a fall-back). Its words are the engines'
    (templates, or the model's with ``--nlg llm``).
    """

    def __init__(self, task: Task, engines: Engines) -> None:
        self.task, self.engines = task, engines
        self.allocator = LLMAllocator(task, engines.client)
        self.generation = engines.generation(task)
        self._rng = np.random.default_rng(0)
        self._dialog: list[tuple[str, str]] = []
        self._plan: dict[int, Agent] = {}

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        self._rng, self._dialog, self._plan = rng, [], {}

    def act(self, observation: Observation) -> RobotAction:
        task, nxt = self.task, observation.next_step
        if observation.human_utterance is not None:
            self._dialog.append(("human", observation.human_utterance.text))
        if nxt >= len(task.steps):
            return RobotAction.wait()
        try:
            agents = self.allocator.allocate(observation.state, nxt, self._dialog)
            self._plan = dict(zip(range(nxt, len(task.steps)), agents, strict=True))
        except LanguageModelError as exc:
            self.engines.client.usage.fallback(self.allocator.part, str(exc))
            for s in range(nxt, len(task.steps)):
                can = task.steps[s].robot.success > 0
                self._plan.setdefault(s, Agent.ROBOT if can else Agent.HUMAN)
        if self._plan[nxt] is Agent.ROBOT:
            return RobotAction.do(nxt)
        agents = [self._plan[s] for s in range(nxt, len(task.steps))]
        run = human_run(task, agents, nxt, hierarchy=True)
        text = self.generation.line(
            RobotAct.ASK_FOR_HELP.value, (), run, self._rng, dialog=self._dialog
        )
        self._dialog.append(("robot", text))
        return RobotAction.say(RobotAct.ASK_FOR_HELP, text, human_steps=run)

    def annotations(self) -> dict[str, object]:
        nxt = min(self._plan, default=0)
        return {"allocation": "".join(self._plan[s].value for s in sorted(self._plan) if s >= nxt)}


def _micobot(**options: object) -> Factory:
    def make(
        task: Task, profile: HumanProfile, box: ProgramRunner, p_c: float, engines: Engines
    ) -> Setup:
        parts = engines.policy_parts(task)
        return Setup(MicobotPolicy(task, runner=box, **parts, **options), profile)  # type: ignore[arg-type]

    return make


def _oracle(
    task: Task, profile: HumanProfile, box: ProgramRunner, p_c: float, engines: Engines
) -> Setup:
    """Knows the person's true p_help and the robot's true success rates."""
    q = PriorRobotQ(World(task))
    parts = engines.policy_parts(task)
    parts.pop("estimator", None)
    policy = MicobotPolicy(
        task, runner=box, q_robot=q, fixed_p_help=max(0.02, profile.p_help), **parts
    )
    return Setup(policy, profile)


def _r_init(
    task: Task, profile: HumanProfile, box: ProgramRunner, p_c: float, engines: Engines
) -> Setup:
    """Only the robot initiates: the person never volunteers, asks or proposes."""
    policy = MicobotPolicy(task, runner=box, initiative="robot", **engines.policy_parts(task))
    return Setup(policy, replace(profile, initiative=0.0))


def _recb(
    task: Task, profile: HumanProfile, box: ProgramRunner, p_c: float, engines: Engines
) -> Setup:
    """RECB: each step to the human with MICoBot's measured share p_c; a perfectly helpful
    person; oracle robot primitives (paper, Sec. V)."""
    policy = FixedAllocationPolicy(task, lambda step, rng: bool(rng.random() < p_c))
    return Setup(policy, replace(profile, p_help=1.0, initiative=0.0), PerfectSkills(task))


def _b2(
    task: Task, profile: HumanProfile, box: ProgramRunner, p_c: float, engines: Engines
) -> Setup:
    """B2 (Table II): the robot does every step it has any chance at, with its real skills;
    the person does the rest and always agrees."""
    policy = FixedAllocationPolicy(task, lambda step, rng: task.steps[step].robot.success == 0)
    return Setup(policy, replace(profile, p_help=1.0, initiative=0.0))


def _llm(
    task: Task, profile: HumanProfile, box: ProgramRunner, p_c: float, engines: Engines
) -> Setup:
    """The paper's LLM baseline: a language model allocates, the robot follows."""
    return Setup(LLMAllocationPolicy(task, engines), profile)


def _rl(
    task: Task, profile: HumanProfile, box: ProgramRunner, p_c: float, engines: Engines
) -> Setup:
    """The hierarchical RL baseline (Appendix H), trained with p_help = 1."""
    from micobot.rl import RLPolicy

    return Setup(RLPolicy(task), profile)


def _b1(
    task: Task, profile: HumanProfile, box: ProgramRunner, p_c: float, engines: Engines
) -> Setup:
    """B1 (Table II): the LLM baseline with oracle skills and a person who always agrees."""
    person = replace(profile, p_help=1.0, initiative=0.0)
    return Setup(LLMAllocationPolicy(task, engines), person, PerfectSkills(task))


def _coin(step: int, rng: np.random.Generator) -> bool:
    return bool(rng.random() < 0.5)


def _plain(make: Callable[[Task], RobotPolicy]) -> Factory:
    def factory(
        task: Task, profile: HumanProfile, box: ProgramRunner, p_c: float, engines: Engines
    ) -> Setup:
        return Setup(make(task), profile)

    return factory


METHODS: dict[str, Factory] = {
    "micobot": _micobot(),
    "ask": _plain(AskForHelpPolicy),
    "random": _plain(lambda task: FixedAllocationPolicy(task, _coin, redraw=True)),
    "oracle": _oracle,
    "recb": _recb,
    "b2": _b2,
    "llm": _llm,
    "b1": _b1,
    "r-init": _r_init,
    "h-init": _micobot(initiative="human"),
    "no-p-help": _micobot(fixed_p_help=0.5),
    "no-hierarchy": _micobot(hierarchy=False),
    "rl": _rl,
}
"""Every method :mod:`micobot.bench` can run, by name. ``recb`` needs MICoBot's episodes;
``llm`` and ``b1`` need a language model (:data:`NEEDS_LLM`)."""

NEEDS_LLM = frozenset({"llm", "b1"})
