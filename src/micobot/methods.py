"""The methods: one registry that turns a method's name into a robot and the person it meets.

Every front end builds its episode here (``micobot run``, ``chat``, ``serve`` and
``bench``), so a method means the same thing wherever it is named. :func:`build` returns a
:class:`Setup`: the robot's policy, the simulated person's profile as the method plays it
(RECB and B2 assume a person who always agrees; R-init one who never takes the
initiative), and the robot's physical executor (the simulator's skills, oracle skills for
RECB and B1, behind the operator's gate when one is asked for).

MICoBot and its ablations take their language parts from the engines (offline by
default); ``llm`` and ``b1`` need a language model; ``rl`` runs the policy trained with
``micobot train-rl`` that ships with the task (:mod:`micobot.rl`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from micobot.baselines import FixedAllocationPolicy, LLMAllocationPolicy
from micobot.engines import Engine, Engines
from micobot.errors import MicobotError
from micobot.executors import (
    OperatorGate,
    PerfectSkills,
    PhysicalExecutor,
    SimulatedSkills,
)
from micobot.interaction import RobotPolicy
from micobot.planner import Initiative
from micobot.program.metaplanner import ProgramRunner
from micobot.qfunctions import PriorRobotQ, QFunction
from micobot.robot import AskForHelpPolicy, MicobotPolicy
from micobot.robotq import robot_q
from micobot.sim.humans import HumanProfile
from micobot.task import MAX_ALPHA, Step, Task
from micobot.world import shared_world


@dataclass(frozen=True)
class RobotOptions:
    """What a front end asks of the robot (its flags, parsed). A method overrides what it
    fixes: ``h-init`` is MICoBot with ``initiative`` set to human, whatever was asked.

    Attributes:
        alpha: The human-effort factor (the task's when ``None``).
        qr: The robot's Q-function (:func:`micobot.robotq.robot_q`'s spec).
        rl_policy: The RL baseline's policy: ``default`` (the one shipped with a built-in
            task) or the folder of one from ``micobot train-rl``.
        hierarchy: Talk about abstract steps.
        initiative: Who may take the initiative.
        fixed_p_help: Hold p_H at this value (the "w/o p_H" ablation).
        p_c: RECB's share of steps for the person (MICoBot's measured share).
        confirm: Shows each physical action to an operator, who lets it run (``True``) or
            blocks it; ``None``: no gate.
        offline_meta: Keep the meta-planner offline whatever the engines say (the browser
            demo: nothing a visitor types may steer the code the sandbox runs).
        robot: A real robot's executor (:class:`micobot.remote.RemoteRobot`): it does the
            physical steps instead of the simulator's or the oracle's skills.
    """

    alpha: float | None = None
    qr: str = "default"
    rl_policy: str = "default"
    hierarchy: bool = True
    initiative: Initiative = Initiative.MIXED
    fixed_p_help: float | None = None
    p_c: float = 0.5
    confirm: Callable[[Step], bool] | None = None
    offline_meta: bool = False
    robot: PhysicalExecutor | None = None

    def __post_init__(self) -> None:
        if self.alpha is not None and not 0 < self.alpha <= MAX_ALPHA:
            raise ValueError(f"alpha must be in (0, {MAX_ALPHA:g}], got {self.alpha}")
        if self.fixed_p_help is not None and not 0.02 <= self.fixed_p_help <= 1.0:
            raise ValueError(f"fixed p_H must be in [0.02, 1], got {self.fixed_p_help}")
        if not 0.0 <= self.p_c <= 1.0:
            raise ValueError(f"p_c must be in [0, 1], got {self.p_c}")
        object.__setattr__(self, "initiative", Initiative(self.initiative))


@dataclass(frozen=True)
class Setup:
    """What a method puts in place for one episode."""

    policy: RobotPolicy
    profile: HumanProfile
    robot: PhysicalExecutor


@dataclass(frozen=True)
class _Build:
    """What a method's factory is handed."""

    task: Task
    profile: HumanProfile
    options: RobotOptions
    engines: Engines
    runner: ProgramRunner | None

    def q_robot(self) -> QFunction:
        return robot_q(shared_world(self.task), self.options.qr)

    def micobot(
        self,
        *,
        initiative: Initiative | None = None,
        fixed_p_help: float | None = None,
        hierarchy: bool | None = None,
        learn: bool = True,
    ) -> MicobotPolicy:
        """MICoBot with the options, except what the method fixes (not ``None``)."""
        o = self.options
        if initiative is not None:
            o = replace(o, initiative=initiative)
        if fixed_p_help is not None:
            o = replace(o, fixed_p_help=fixed_p_help)
        if hierarchy is not None:
            o = replace(o, hierarchy=hierarchy)
        parts = self.engines.robot_parts(self.task)
        if o.offline_meta and self.engines.choice.meta is not Engine.OFFLINE:
            raise MicobotError("this front end keeps the meta-planner offline (docs/web.md)")
        return MicobotPolicy(
            self.task,
            runner=self.runner,
            alpha=o.alpha,
            q_robot=self.q_robot(),
            hierarchy=o.hierarchy,
            initiative=o.initiative,
            fixed_p_help=o.fixed_p_help,
            parser=parts.parser,
            estimator=parts.estimator,
            meta=parts.meta,
            generation=parts.generation,
            fallback_meta=parts.fallback_meta,
            learn=learn,
        )


@dataclass(frozen=True)
class Method:
    """One method of the comparison.

    Attributes:
        summary: What it is, in a line (``micobot bench --help`` and the docs).
        make: Builds its policy, and the person and skills it plays with.
        needs_llm: It needs a language model whatever the engines.
        with_people: It can play with a real person (``micobot chat``): it neither needs
            the simulated person's hidden parameters nor changes them.
    """

    summary: str
    make: Callable[[_Build], tuple[RobotPolicy, HumanProfile, PhysicalExecutor | None]]
    needs_llm: bool = False
    with_people: bool = False


def _always_agrees(profile: HumanProfile) -> HumanProfile:
    return replace(profile, p_help=1.0, initiative=0.0)


def _coin(step: int, rng: np.random.Generator) -> bool:
    return bool(rng.random() < 0.5)


def _ask(b: _Build) -> tuple[RobotPolicy, HumanProfile, PhysicalExecutor | None]:
    o = b.options
    policy = AskForHelpPolicy(b.task, alpha=o.alpha, q_robot=b.q_robot(), hierarchy=o.hierarchy)
    return policy, b.profile, None


def _oracle(b: _Build) -> tuple[RobotPolicy, HumanProfile, PhysicalExecutor | None]:
    """Knows the person's true p_help and the robot's true success rates."""
    parts = b.engines.robot_parts(b.task)
    policy = MicobotPolicy(
        b.task,
        runner=b.runner,
        alpha=b.options.alpha,
        q_robot=PriorRobotQ(shared_world(b.task)),
        fixed_p_help=max(0.02, b.profile.p_help),
        parser=parts.parser,
        meta=parts.meta,
        generation=parts.generation,
        fallback_meta=parts.fallback_meta,
        learn=False,  # it knows the true success rates already
    )
    return policy, b.profile, None


def _recb(b: _Build) -> tuple[RobotPolicy, HumanProfile, PhysicalExecutor | None]:
    """Each step to the person with MICoBot's measured share p_c; a perfectly helpful
    person; oracle robot primitives (paper, Sec. V)."""
    p_c = b.options.p_c
    policy = FixedAllocationPolicy(b.task, lambda step, rng: bool(rng.random() < p_c))
    return policy, _always_agrees(b.profile), PerfectSkills(b.task)


def _b2(b: _Build) -> tuple[RobotPolicy, HumanProfile, PhysicalExecutor | None]:
    """The robot does every step it has any chance at, with its real skills; the person
    does the rest and always agrees (Table II)."""
    task = b.task
    policy = FixedAllocationPolicy(task, lambda step, rng: task.steps[step].robot.success == 0)
    return policy, _always_agrees(b.profile), None


def _rl(b: _Build) -> tuple[RobotPolicy, HumanProfile, PhysicalExecutor | None]:
    from micobot.rl import RLPolicy, load_actor

    spec = b.options.rl_policy
    actor = None if spec == "default" else load_actor(Path(spec), b.task)
    return RLPolicy(b.task, actor), b.profile, None


METHODS: Mapping[str, Method] = {
    "micobot": Method("MICoBot", lambda b: (b.micobot(), b.profile, None), with_people=True),
    "ask": Method("Eq. 1 and plain requests, no negotiation", _ask, with_people=True),
    "random": Method(
        "either agent for each step, 50% each, drawn every turn",
        lambda b: (FixedAllocationPolicy(b.task, _coin, redraw=True), b.profile, None),
    ),
    "oracle": Method("MICoBot knowing p_help and the robot's true skills", _oracle),
    "recb": Method("RECB: MICoBot's human share at random; oracle skills", _recb),
    "b2": Method("B2: the robot does what it can, the person always agrees", _b2),
    "llm": Method(
        "a language model allocates, the robot follows",
        lambda b: (LLMAllocationPolicy(b.task, b.engines), b.profile, None),
        needs_llm=True,
    ),
    "b1": Method(
        "B1: the LLM baseline with oracle skills and a person who always agrees",
        lambda b: (
            LLMAllocationPolicy(b.task, b.engines),
            _always_agrees(b.profile),
            PerfectSkills(b.task),
        ),
        needs_llm=True,
    ),
    "r-init": Method(
        "MICoBot where only the robot initiates dialog",
        lambda b: (
            b.micobot(initiative=Initiative.ROBOT),
            replace(b.profile, initiative=0.0),
            None,
        ),
        with_people=True,
    ),
    "h-init": Method(
        "MICoBot where only the person initiates dialog",
        lambda b: (b.micobot(initiative=Initiative.HUMAN), b.profile, None),
        with_people=True,
    ),
    "no-p-help": Method(
        "MICoBot with p_H held at 0.5",
        lambda b: (b.micobot(fixed_p_help=0.5), b.profile, None),
        with_people=True,
    ),
    "no-hierarchy": Method(
        "MICoBot talking in low-level steps",
        lambda b: (b.micobot(hierarchy=False), b.profile, None),
        with_people=True,
    ),
    "fixed-qr": Method(
        "MICoBot with the paper's fixed Q_R: it does not learn from its own failures",
        lambda b: (b.micobot(learn=False), b.profile, None),
        with_people=True,
    ),
    "rl": Method("the hierarchical RL baseline (Appendix H), trained with p_help = 1", _rl),
}
"""Every method by name. ``recb`` needs MICoBot's measured share (``bench`` runs it after
MICoBot); ``llm`` and ``b1`` need a language model (:data:`NEEDS_LLM`)."""

NEEDS_LLM = frozenset(name for name, m in METHODS.items() if m.needs_llm)


def build(
    method: str,
    task: Task,
    profile: HumanProfile,
    *,
    options: RobotOptions | None = None,
    engines: Engines | None = None,
    runner: ProgramRunner | None = None,
) -> Setup:
    """The robot, person and skills of ``method`` for one episode of ``task``.

    Args:
        method: A name in :data:`METHODS`.
        task: The task.
        profile: The simulated person's hidden parameters, before the method's changes.
        options: What the front end asks of the robot.
        engines: The language engines (offline by default).
        runner: The sandbox MICoBot's programs run in (one of its own by default).

    Raises:
        MicobotError: for an unknown method, a Q-function or RL policy that cannot be
            loaded, or a meta-planner the options keep offline.
    """
    spec = METHODS.get(method)
    if spec is None:
        raise MicobotError(f"unknown method '{method}': use {', '.join(METHODS)}")
    opts = options or RobotOptions()
    context = _Build(task, profile, opts, engines or Engines(), runner)
    policy, person, robot = spec.make(context)
    skills = opts.robot or robot or SimulatedSkills(task)
    if opts.confirm is not None:
        skills = OperatorGate(skills, opts.confirm)
    return Setup(policy, person, skills)
