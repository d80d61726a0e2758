"""Dialog: the acts both speakers use (`acts`), the offline understanding (`understanding`)
and the robot's wording (`phrasing`, over `templates/*.yaml`)."""

from __future__ import annotations

from micobot.dialog.acts import HumanAct, RobotAct, Speaker, Utterance

__all__ = ["HumanAct", "RobotAct", "Speaker", "Utterance"]
