"""Dialog: the acts both speakers use, and (later) understanding and generation."""

from __future__ import annotations

from micobot.dialog.acts import HumanAct, RobotAct, Speaker, Utterance

__all__ = ["HumanAct", "RobotAct", "Speaker", "Utterance"]
