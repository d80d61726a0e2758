"""A person at a terminal as the human partner: `micobot chat`.

:class:`TerminalHuman` meets the :class:`~micobot.sim.collaboration.SimulatedHuman`
protocol with a real person: each turn it shows what the robot just said and did, reads a
line (Enter alone is silence), and commits the person to the steps their words accept or
volunteer for, so that their avatar does them in the simulator. The words reach the robot
as text; the robot understands them with its own parser, like any other utterance.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from micobot.agent import Agent
from micobot.dialog.acts import HumanAct, RobotAct, Speaker, Utterance
from micobot.dialog.understanding import OfflineParser
from micobot.sim.collaboration import HumanTurn, HumanView
from micobot.task import Task

HELP = """Type what you would say to the robot; press Enter alone to stay silent.
  /state  the plan: who does each step, what is done, the robot's p_H
  /help   this text
  /quit   end the episode"""


class QuitChat(Exception):
    """The person typed /quit."""


class TerminalHuman:
    """The human partner, typed by a person.

    Args:
        read: Reads one line after showing a prompt (``input`` at a terminal).
        write: Shows one line.
        describe_state: Returns the /state text (the plan tree and p_H).
        max_chars: Longer lines are cut to this length.
    """

    def __init__(
        self,
        read: Callable[[str], str],
        write: Callable[[str], None],
        describe_state: Callable[[], str],
        *,
        max_chars: int = 500,
    ) -> None:
        self.read, self.write, self.describe_state = read, write, describe_state
        self.max_chars = max_chars
        self._parser: OfflineParser | None = None
        self._introduced = False

    def reset(self, task: Task, rng: np.random.Generator) -> Utterance | None:
        self._parser = OfflineParser(task)
        self._introduced = False
        return None

    def respond(self, view: HumanView) -> HumanTurn:
        assert self._parser is not None
        task = view.task
        if not self._introduced:  # once the episode is really under way
            self.write(f"You and the robot will {task.title.lower()}. {task.description}")
            self.write(HELP)
            self._introduced = True
        if view.robot_did is not None:
            step = task.steps[view.robot_did]
            outcome = "did" if view.robot_succeeded else "tried and failed"
            self.write(f"robot {outcome} step {step.number}: {step.primitive}")
        said = view.robot_utterance
        if said is not None:
            self.write(f"robot: {said.text}")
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


def plan_tree(
    task: Task,
    done_by: tuple[Agent | None, ...],
    next_step: int,
    allocation: str,
    allocation_from: int,
    p_help: float,
) -> str:
    """The plan hierarchy with each step's agent (done or planned) and status, and p_H.

    ``allocation`` is the robot's latest plan, one letter per step from step index
    ``allocation_from`` on.
    """
    lines = [f"p_H (the robot's estimate that you help when asked): {p_help:.2f}"]
    planned = dict(zip(range(allocation_from, len(task.steps)), allocation, strict=False))
    for a, abstract in enumerate(task.plan):
        lines.append(f"{a + 1}. {abstract.name}")
        for s in task.bundles[a]:
            step = task.steps[s]
            if done_by[s] is not None:
                status = f"done by {'the robot' if done_by[s] is Agent.ROBOT else 'you'}"
            else:
                who = planned.get(s)
                status = {"R": "robot (planned)", "H": "you (planned)"}.get(who or "", "open")
                if s == next_step:
                    status += ", next"
            lines.append(f"   {step.number}. {step.primitive}  [{status}]")
    return "\n".join(lines)
