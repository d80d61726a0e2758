"""The interaction contract: the values and protocols the robot and its world exchange.

Both sides import this module and nothing of each other: the episode loop
(:mod:`micobot.sim.runner`) and the simulation know a :class:`RobotPolicy` by this
protocol, never the planner behind it; the robot knows an :class:`Observation`, never
the simulator that made it. (dm_env's ``_environment.py`` plays the same part.)

:class:`Move` is the one vocabulary for what the robot does next. The planner's
:class:`~micobot.program.api.Decision`, the verbal executor, the templates and
:class:`~micobot.sim.env.CollabEnv`'s action space all use it, through :data:`MOVES`.
Adding a verbal primitive means a member here and its row in :data:`MOVES`, its lines in
``dialog/templates/robot.yaml``, and its call in the Program API
(:mod:`micobot.program.api`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Protocol

import numpy as np

from micobot.agent import Agent
from micobot.dialog.acts import RobotAct, Speaker, Utterance
from micobot.task import Task
from micobot.world import WorldState


class Move(StrEnum):
    """What the robot does next. The order is :class:`~micobot.sim.env.CollabEnv`'s
    integer action ``type``."""

    DO_NEXT = "do_next"  # perform the next plan step
    ASK = "ask"  # ask the person for steps
    PROPOSE_SPLIT = "propose_split"  # offer to take some steps if the person takes others
    EXPLAIN = "explain"  # say it cannot do a step, and ask the person for it
    ACCEPT = "accept"  # take up the person's request or offer
    REJECT = "reject"  # turn the person's request down (a step it cannot do)
    WAIT = "wait"  # do nothing this turn
    CONFIRM = "confirm"  # check what the person meant before committing them to it
    ANSWER = "answer"  # answer the person's question

    @property
    def spec(self) -> MoveSpec:
        return MOVES[self]

    @classmethod
    def from_action(cls, index: int) -> Move:
        """The move of an environment's integer action.

        Raises:
            ValueError: for an index outside the action space.
        """
        members = list(cls)
        if not 0 <= index < len(members):
            raise ValueError(f"a move is 0 to {len(members) - 1}, got {index}")
        return members[index]

    @property
    def action(self) -> int:
        """The environment's integer action for this move."""
        return list(Move).index(self)


@dataclass(frozen=True)
class MoveSpec:
    """How a :class:`Move` is said, counted and worded.

    Attributes:
        act: The dialog act it is said as (``None``: not words).
        template: The key of its lines in ``dialog/templates/robot.yaml``.
        template_without_robot_steps: The key when the move names no robot step (an
            acceptance of the person's offer is a thank-you).
        about: Whose steps fill a template's ``{steps}`` slot; ``None`` for both, in
            ``{robot_part}`` and ``{human_part}``.
        asks: It asks the person for steps (a help request, answered by accept or refuse).
        accept: What it answers the person, for a response.
        template_with_reason: The key when every step it names has a reason in the task
            file (``why``: what the robot says when it explains).
    """

    act: RobotAct | None
    template: str | None = None
    template_without_robot_steps: str | None = None
    about: Agent | None = Agent.HUMAN
    asks: bool = False
    accept: bool | None = None
    template_with_reason: str | None = None

    def template_for(self, robot_steps: Sequence[int]) -> str:
        """The template key for a line naming ``robot_steps``."""
        assert self.template is not None, "a move without words has no template"
        if not robot_steps and self.template_without_robot_steps is not None:
            return self.template_without_robot_steps
        return self.template


MOVES: Mapping[Move, MoveSpec] = {
    Move.DO_NEXT: MoveSpec(None),
    Move.ASK: MoveSpec(RobotAct.ASK_FOR_HELP, "ask_for_human_help", asks=True),
    Move.PROPOSE_SPLIT: MoveSpec(RobotAct.PROPOSE_SPLIT, "propose_split", about=None, asks=True),
    Move.EXPLAIN: MoveSpec(
        RobotAct.EXPLAIN_INCAPABILITY,
        "explain_incapability",
        asks=True,
        template_with_reason="explain_incapability_why",
    ),
    Move.ACCEPT: MoveSpec(
        RobotAct.RESPOND, "respond_accept", "respond_thanks", about=Agent.ROBOT, accept=True
    ),
    Move.REJECT: MoveSpec(RobotAct.RESPOND, "respond_reject", accept=False),
    Move.WAIT: MoveSpec(None),
    Move.CONFIRM: MoveSpec(RobotAct.CONFIRM, "confirm", asks=True),
    Move.ANSWER: MoveSpec(RobotAct.RESPOND, "answer"),
}
"""Every move's row: the one table the executors, templates and environments read."""


@dataclass(frozen=True)
class RobotAction:
    """What the robot does in one environment step; build it with the named constructors."""

    move: Move
    step: int | None = None
    utterance: Utterance | None = None

    @classmethod
    def do(cls, step: int) -> RobotAction:
        """Perform low-level step ``step`` (0-based), which must be the next in the plan."""
        return cls(Move.DO_NEXT, step=step)

    @classmethod
    def say(
        cls,
        move: Move,
        text: str,
        *,
        robot_steps: Sequence[int] = (),
        human_steps: Sequence[int] = (),
    ) -> RobotAction:
        """Say a verbal move: ``human_steps`` are asked of the human (or refused, for
        :attr:`Move.REJECT`), ``robot_steps`` taken on by the robot.

        Raises:
            ValueError: for a move that is not words.
        """
        spec = move.spec
        if spec.act is None:
            raise ValueError(f"{move.value} is not said: use RobotAction.do or .wait")
        utterance = Utterance(
            Speaker.ROBOT, spec.act, text, tuple(robot_steps), tuple(human_steps), spec.accept
        )
        return cls(move, utterance=utterance)

    @classmethod
    def wait(cls) -> RobotAction:
        return cls(Move.WAIT)


class StepResult(StrEnum):
    """What the robot's last move came to."""

    SUCCESS = "success"
    FAILURE = "failure"
    INVALID = "invalid"  # an attempt at a step that is not next: nothing happens
    BLOCKED = "blocked"  # the operator blocked the physical action
    SAID = "said"


class Termination(StrEnum):
    """Why an episode ended (paper, Sec. V), ``max_steps`` for truncation, or
    ``robot_lost`` when a real robot's driver is gone (a fault, not a result)."""

    SUCCESS = "success"
    IRRECOVERABLE_FAILURE = "irrecoverable_failure"
    INFEASIBLE_TWICE = "infeasible_twice"
    HUMAN_REFUSED_TWICE = "human_refused_twice"
    MAX_STEPS = "max_steps"
    ROBOT_LOST = "robot_lost"  # the robot's driver went away (docs/robot.md)

    @property
    def words(self) -> str:
        """The ending in plain words, for people (``micobot run`` and ``chat``, the web page)."""
        return _ENDINGS[self]


_ENDINGS = {
    Termination.SUCCESS: "the task is done",
    Termination.IRRECOVERABLE_FAILURE: "a step failed in a way that cannot be undone",
    Termination.INFEASIBLE_TWICE: "the robot was twice in a row given a step it cannot do",
    Termination.HUMAN_REFUSED_TWICE: "the person twice refused a step the robot cannot do",
    Termination.MAX_STEPS: "the step budget ran out (4 environment steps per plan step)",
    Termination.ROBOT_LOST: "the robot's driver stopped answering",
}


@dataclass(frozen=True)
class Observation:
    """What the robot observes after each environment step.

    ``human_utterance`` carries the human's dialog act as well as the words; a robot that
    understands language itself should read only ``text``.
    """

    state: WorldState
    next_step: int
    done_by: tuple[Agent | None, ...]
    human_utterance: Utterance | None
    last_result: StepResult | None
    turn: int
    time_s: float

    @property
    def last_doer(self) -> Agent | None:
        """Who did the step before the next one (``None`` at the start)."""
        return self.done_by[self.next_step - 1] if self.next_step else None


@dataclass(frozen=True)
class HumanView:
    """What the human perceives of the robot's move before answering."""

    task: Task
    state: WorldState
    next_step: int
    done_by: tuple[Agent | None, ...]
    committed: frozenset[int]
    robot_utterance: Utterance | None
    robot_did: int | None
    robot_succeeded: bool | None
    turn: int


@dataclass(frozen=True)
class HumanTurn:
    """The human's answer: what it says (or ``None``), and the steps it commits to do."""

    utterance: Utterance | None = None
    commits: tuple[int, ...] = ()


class SimulatedHuman(Protocol):
    """The human partner: a simulated person, or a real one typing (see
    :mod:`micobot.person`).

    A ``label`` attribute, where there is one, names the model of the person
    (``calibrated@2``, ``legacy@1``, ``typed``); every episode's summary records it (the
    class's name otherwise).
    """

    def reset(self, task: Task, rng: np.random.Generator) -> Utterance | None:
        """Start an episode; return an opening line (or ``None``)."""
        ...

    def respond(self, view: HumanView) -> HumanTurn:
        """Answer the robot's move."""
        ...


class EventKind(StrEnum):
    SAY = "say"  # a line of dialog
    DO = "do"  # a plan step done
    FAIL = "fail"  # a robot attempt that failed, or a step it tried out of turn
    BLOCKED = "blocked"  # a physical action the operator blocked


@dataclass
class Event:
    """One thing that happened, as the log records it."""

    time_s: float
    turn: int
    speaker: Speaker
    kind: EventKind
    text: str
    act: str | None = None
    step: int | None = None
    robot_steps: tuple[int, ...] = ()
    human_steps: tuple[int, ...] = ()

    def to_json(self) -> dict[str, object]:
        out: dict[str, object] = {
            "time_s": round(self.time_s, 3),
            "turn": self.turn,
            "speaker": self.speaker.value,
            "kind": self.kind.value,
            "text": self.text,
        }
        if self.act is not None:
            out["act"] = self.act
        if self.step is not None:
            out["step"] = self.step + 1
        if self.robot_steps:
            out["robot_steps"] = [s + 1 for s in self.robot_steps]
        if self.human_steps:
            out["human_steps"] = [s + 1 for s in self.human_steps]
        return out


LogValue = str | int | float | bool | None


@dataclass(frozen=True)
class TurnReport:
    """What a policy tells the log (and a front end) of its state after a turn.

    Attributes:
        p_help: Its estimate of p_H (``None`` for a policy that keeps none).
        allocation: Its latest allocation, one letter per step from ``allocation_from``.
        allocation_from: The 1-based step the allocation starts at (``None``: not known).
        relaxed: The dialog constraints it gave up, as written.
        faults: Program faults so far (MICoBot's fault recovery).
        fault_messages: The latest fault messages.
        heard: Its understanding of the person's latest line, as JSON.
        extra: A policy's own fields (the RL baseline's two actions, say).
    """

    p_help: float | None = None
    allocation: str = ""
    allocation_from: int | None = None
    relaxed: tuple[str, ...] = ()
    faults: int = 0
    fault_messages: tuple[str, ...] = ()
    heard: Mapping[str, object] | None = None
    extra: Mapping[str, LogValue] = field(default_factory=dict)

    def to_json(self) -> dict[str, object]:
        return {
            "p_help": self.p_help,
            "allocation": self.allocation,
            "allocation_from": self.allocation_from,
            "relaxed": list(self.relaxed),
            "faults": self.faults,
            "fault_messages": list(self.fault_messages),
            "heard": dict(self.heard) if self.heard is not None else None,
            **self.extra,
        }

    def allocation_start(self, next_step: int) -> int:
        """The 0-based index of the allocation's first step (``next_step`` when unknown)."""
        return self.allocation_from - 1 if self.allocation_from is not None else next_step


class RobotPolicy(Protocol):
    """Chooses the robot's action each environment step."""

    def reset(self, task: Task, rng: np.random.Generator) -> None: ...

    def act(self, observation: Observation) -> RobotAction: ...

    def report(self) -> TurnReport:
        """What the log records of the policy's state (p_H, allocation, ...)."""
        ...
