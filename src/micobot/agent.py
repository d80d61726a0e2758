"""The two agents that share a task: the robot and the human."""

from __future__ import annotations

from enum import StrEnum


class Agent(StrEnum):
    """Who performs a step. The value is the one-letter code used in allocations."""

    ROBOT = "R"
    HUMAN = "H"

    @property
    def other(self) -> Agent:
        return Agent.HUMAN if self is Agent.ROBOT else Agent.ROBOT

    @classmethod
    def parse(cls, text: str) -> Agent:
        """Read ``R``/``H``/``robot``/``human`` (any case)."""
        key = text.strip().lower()
        if key in ("r", "robot"):
            return cls.ROBOT
        if key in ("h", "human"):
            return cls.HUMAN
        raise ValueError(f"unknown agent {text!r}: use R (robot) or H (human)")
