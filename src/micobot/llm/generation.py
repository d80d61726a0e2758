"""The robot's words from a language model, with the templates as their fall-back."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from micobot.dialog.phrasing import TemplateGeneration, describe_steps
from micobot.interaction import Move
from micobot.llm.answers import spoken_line
from micobot.llm.client import LanguageModelError, LLMClient
from micobot.llm.prompts import prompt
from micobot.task import Task


class LLMGeneration:
    """Words one verbal primitive with the ``speak`` prompt (see
    :class:`~micobot.dialog.phrasing.Generation`). An empty, over-long or code-bearing
    line is fed back; then the template's line is used and the fall-back counted."""

    part = "nlg"

    def __init__(
        self, task: Task, client: LLMClient, fallback: TemplateGeneration | None = None
    ) -> None:
        self.task, self.client = task, client
        self.fallback = fallback or TemplateGeneration(task)

    def reset(self) -> None:
        self.fallback.reset()

    def line(
        self,
        move: Move,
        robot_steps: Sequence[int],
        human_steps: Sequence[int],
        rng: np.random.Generator,
        *,
        dialog: Sequence[tuple[str, str]] = (),
    ) -> str:
        task = self.task
        data = {
            "task": task.title,
            "act": move.spec.template_for(robot_steps),
            "robot_steps": describe_steps(task, robot_steps) if robot_steps else "",
            "human_steps": describe_steps(task, human_steps) if human_steps else "",
            "dialog": [{"speaker": s, "text": t} for s, t in dialog[-6:]],
        }
        try:
            return self.client.ask(self.part, prompt("speak").messages(data), spoken_line)
        except LanguageModelError as exc:
            self.client.usage.fallback(self.part, str(exc))
            return self.fallback.line(move, robot_steps, human_steps, rng, dialog=dialog)
