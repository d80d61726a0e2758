"""A real person as the human partner, and the plan as they see it.

:class:`TerminalHuman` meets the :class:`~micobot.interaction.SimulatedHuman` protocol
with a real person: each turn it shows what the robot just said and did, reads a line
(Enter alone is silence), and commits the person to the steps their words accept or
volunteer for, so that their avatar does them in the simulator. The words reach the robot
as text; the robot understands them with its own parser, like any other utterance. The
terminal chat (``micobot chat``) reads lines from ``input``; the browser demo
(:mod:`micobot.web`) from a session's inbox.

:func:`plan_progress` and :func:`plan_tree` show the plan's progress: each step's status
and agent, done or planned by the robot's latest allocation (its
:class:`~micobot.interaction.TurnReport`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from micobot.agent import Agent
from micobot.dialog.acts import HumanAct, RobotAct, Speaker, Utterance
from micobot.dialog.understanding import OfflineParser
from micobot.interaction import HumanTurn, HumanView, TurnReport
from micobot.task import Task
from micobot.world import World

COMMANDS = {
    "/state": "the plan: who does each step, what is done, the robot's p_H",
    "/help": "this text",
    "/quit": "end the episode (the transcript so far is kept)",
}
HELP = "Type what you would say to the robot; press Enter alone to stay silent.\n" + "\n".join(
    f"  {word:<7} {what}" for word, what in COMMANDS.items()
)


class QuitChat(Exception):
    """The person typed /quit."""


class TerminalHuman:
    """The human partner, typed by a person (``label``: ``typed``).

    Args:
        read: Reads one line after showing a prompt (``input`` at a terminal).
        write: Shows one line.
        describe_state: Returns the /state text (the plan tree and p_H).
        max_chars: Longer lines are cut to this length.
        narrate: Write the introduction and what the robot did and said before each
            prompt; a front end that shows the episode's events itself (the browser
            demo) turns this off.
    """

    def __init__(
        self,
        read: Callable[[str], str],
        write: Callable[[str], None],
        describe_state: Callable[[], str],
        *,
        max_chars: int = 500,
        narrate: bool = True,
    ) -> None:
        self.label = "typed"
        self.read, self.write, self.describe_state = read, write, describe_state
        self.max_chars, self.narrate = max_chars, narrate
        self._parser: OfflineParser | None = None
        self._introduced = False

    def reset(self, task: Task, rng: np.random.Generator) -> Utterance | None:
        self._parser = OfflineParser(task)
        self._introduced = False
        return None

    def respond(self, view: HumanView) -> HumanTurn:
        assert self._parser is not None
        task = view.task
        said = view.robot_utterance
        if self.narrate:
            self._narrate(view)
        if view.next_step >= len(task.steps):
            return HumanTurn()
        while True:
            line = self.read("you> ").strip()[: self.max_chars]
            if line == "/quit":
                raise QuitChat
            if line == "/help":
                self.write(HELP)
            elif line == "/state":
                self.write(self.describe_state())
            elif _is_command(line):  # never sent to the robot as speech, costs no turn
                word = line.split()[0]
                self.write(f"{word} is not a command here ({', '.join(COMMANDS)}); /help says more")
            else:
                break
        if not line:
            return HumanTurn()
        asked = said.human_steps if said is not None and said.act is not RobotAct.RESPOND else ()
        parse = self._parser.parse(line, pending=asked, next_step=view.next_step)
        commits: tuple[int, ...] = ()
        if parse.act in (HumanAct.ACCEPT, HumanAct.VOLUNTEER, HumanAct.PROPOSE_SPLIT):
            commits = parse.human_steps
        utterance = Utterance(Speaker.HUMAN, parse.act, line, parse.robot_steps, parse.human_steps)
        return HumanTurn(utterance, commits)

    def _narrate(self, view: HumanView) -> None:
        task = view.task
        if not self._introduced:  # once the episode is really under way
            self.write(f"You and the robot will {task.title.lower()}. {task.description}")
            self.write(HELP)
            self._introduced = True
        if view.robot_did is not None:
            step = task.steps[view.robot_did]
            outcome = "did" if view.robot_succeeded else "tried and failed"
            self.write(f"robot {outcome} step {step.number}: {step_words(task, view.robot_did)}")
        if view.robot_utterance is not None:
            self.write(f"robot: {view.robot_utterance.text}")


def step_words(task: Task, index: int) -> str:
    """Step ``index`` in plain words (``bring the bowl to the coffee table``), as
    ``micobot tasks show`` says it; its primitive is the code behind the words."""
    step = task.steps[index]
    return World(task).skill(step.primitive).describe(step.primitive.args)


def _is_command(line: str) -> bool:
    """A line that looks like a command (``/plan``), not speech (``/`` alone, ``/ yes``)."""
    return len(line) > 1 and line[0] == "/" and line[1].isalpha()


def plan_tree(
    task: Task, done_by: tuple[Agent | None, ...], next_step: int, report: TurnReport
) -> str:
    """The plan hierarchy with each step's agent (done or planned) and status, and p_H,
    from the robot's latest report."""
    p_help = report.p_help if report.p_help is not None else 0.5
    lines = [f"p_H (the robot's estimate that you help when asked): {p_help:.2f}"]
    abstract = -1
    for row in plan_progress(task, done_by, next_step, report):
        if row.abstract != abstract:
            abstract = row.abstract
            lines.append(f"{abstract + 1}. {row.abstract_name}")
        if row.state is StepState.DONE:
            status = f"done by {'the robot' if row.agent is Agent.ROBOT else 'you'}"
        else:
            who = "robot" if row.agent is Agent.ROBOT else "you"
            status = f"{who} (planned)" if row.state is StepState.PLANNED else "open"
            if row.next:
                status += ", next"
        lines.append(f"   {row.number}. {step_words(task, row.index)}  [{status}]")
    return "\n".join(lines)


class StepState(StrEnum):
    """Where a step stands: done, planned by the robot's latest allocation, or neither."""

    DONE = "done"
    PLANNED = "planned"
    OPEN = "open"


@dataclass(frozen=True)
class StepStatus:
    """One low-level step of the plan as the person sees it.

    Attributes:
        index: The step's 0-based index.
        number: Its 1-based number, as the robot says it.
        abstract: The 0-based index of its abstract step.
        abstract_name: The abstract step's name.
        primitive: The primitive, e.g. ``pickplace(bowl, coffee_table)``.
        state: Done, planned or open.
        agent: Who did it (done) or is to do it (planned); ``None`` when open.
        next: Whether it is the next step of the plan.
    """

    index: int
    number: int
    abstract: int
    abstract_name: str
    primitive: str
    state: StepState
    agent: Agent | None
    next: bool


def plan_progress(
    task: Task, done_by: tuple[Agent | None, ...], next_step: int, report: TurnReport
) -> tuple[StepStatus, ...]:
    """Every step's status, in plan order.

    Args:
        task: The task.
        done_by: Who did each step (``None`` for steps not done).
        next_step: The index of the next step.
        report: The robot's latest report: its allocation, one letter (``H``/``R``) per
            step from its first step on.
    """
    first = report.allocation_start(next_step)
    planned = dict(zip(range(first, len(task.steps)), report.allocation, strict=False))
    rows = []
    for a, abstract in enumerate(task.plan):
        for s in task.bundles[a]:
            did = done_by[s]
            letter = planned.get(s)
            if did is not None:
                state, agent = StepState.DONE, did
            elif letter in ("H", "R"):
                state, agent = StepState.PLANNED, Agent(letter)
            else:
                state, agent = StepState.OPEN, None
            rows.append(
                StepStatus(
                    s,
                    task.steps[s].number,
                    a,
                    abstract.name,
                    str(task.steps[s].primitive),
                    state,
                    agent,
                    s == next_step,
                )
            )
    return tuple(rows)
