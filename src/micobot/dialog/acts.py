"""Dialog acts: what a line of dialog does, apart from how it is worded.

The robot's verbal primitives are the paper's (Sec. V): ask for help, propose a split,
explain an incapability, respond to the human. The human's acts are what the robot must
understand: accepting or refusing, asking the robot for steps, volunteering, proposing a
split, informing, small talk.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class Speaker(StrEnum):
    ROBOT = "robot"
    HUMAN = "human"


class RobotAct(StrEnum):
    """The robot's verbal primitives."""

    ASK_FOR_HELP = "ask_for_human_help"
    PROPOSE_SPLIT = "propose_split"
    EXPLAIN_INCAPABILITY = "explain_incapability"
    RESPOND = "respond_to_human"
    CONFIRM = "confirm"  # "Just to check: you'll open the package?"


class HumanAct(StrEnum):
    """What a human utterance does."""

    ACCEPT = "accept"
    REJECT = "reject"
    REQUEST_ROBOT = "request_robot"
    VOLUNTEER = "volunteer"
    PROPOSE_SPLIT = "propose_split"
    INFORM = "inform"
    QUESTION = "question"  # asks the robot something, commits nobody
    SMALLTALK = "smalltalk"
    OTHER = "other"
    UNCLEAR = "unclear"  # the robot is not sure enough of what was meant: it asks back


@dataclass(frozen=True)
class Utterance:
    """One line of dialog with its act.

    Attributes:
        speaker: Who said it.
        act: What it does (a :class:`RobotAct` or a :class:`HumanAct`).
        text: The words.
        robot_steps: Low-level steps (0-based) the line gives to the robot.
        human_steps: Low-level steps the line gives to the human.
        accept: For ``respond_to_human``: whether the robot accepts.
    """

    speaker: Speaker
    act: RobotAct | HumanAct
    text: str
    robot_steps: tuple[int, ...] = ()
    human_steps: tuple[int, ...] = ()
    accept: bool | None = None

    def to_json(self) -> dict[str, object]:
        out: dict[str, object] = {
            "speaker": self.speaker.value,
            "act": self.act.value,
            "text": self.text,
        }
        if self.robot_steps:
            out["robot_steps"] = [s + 1 for s in self.robot_steps]
        if self.human_steps:
            out["human_steps"] = [s + 1 for s in self.human_steps]
        if self.accept is not None:
            out["accept"] = self.accept
        return out
