"""The pure-LLM baseline's allocator (the paper's "LLM" baseline): the model, given the
same symbolic state, dialog, plan, alpha and robot skills as MICoBot, outputs who does
each remaining step."""

from __future__ import annotations

from collections.abc import Sequence

from micobot.agent import Agent
from micobot.dialog.phrasing import describe_primitive
from micobot.llm.answers import AllocationAnswer, read
from micobot.llm.client import AnswerError, LLMClient
from micobot.llm.prompts import prompt
from micobot.task import Task
from micobot.world import WorldState


class LLMAllocator:
    """Asks the ``allocate`` prompt for the allocation of the remaining steps.

    An answer of the wrong length, with letters other than R and H, or that gives the
    robot a step it cannot do (success 0) is fed back with the reason.
    """

    part = "allocator"

    def __init__(self, task: Task, client: LLMClient) -> None:
        self.task, self.client = task, client

    def allocate(
        self, state: WorldState, next_step: int, dialog: Sequence[tuple[str, str]]
    ) -> list[Agent]:
        """The agents of steps ``next_step`` to the last.

        Raises:
            LanguageModelError: when the model gives no valid allocation.
        """
        task = self.task
        remaining = task.steps[next_step:]
        data = {
            "task": task.title,
            "alpha": task.alpha,
            "timeout_s": task.timeout_s,
            "next_step": next_step + 1,
            "steps": [
                {
                    "step": s.number,
                    "does": describe_primitive(task, s.index),
                    "robot_success": s.robot.success,
                    "robot_s": s.robot.duration_s,
                    "human_s": s.human_s,
                }
                for s in remaining
            ],
            "robot_at": state.robot,
            "human_at": state.human,
            "dialog": [{"speaker": who, "text": text} for who, text in dialog[-10:]],
        }

        def check(answer: str) -> list[Agent]:
            letters = "".join(read(AllocationAnswer, answer).allocation.split()).upper()
            if len(letters) != len(remaining):
                raise AnswerError(
                    f"allocation has {len(letters)} letters; give one per step from "
                    f"{next_step + 1} to {len(task.steps)}, {len(remaining)} in all"
                )
            if set(letters) - {"R", "H"}:
                raise AnswerError("allocation may hold only the letters R and H")
            for step, letter in zip(remaining, letters, strict=True):
                if letter == "R" and step.robot.success == 0:
                    raise AnswerError(f"the robot cannot do step {step.number}: give it to H")
            return [Agent(letter) for letter in letters]

        return self.client.ask(self.part, prompt("allocate").messages(data), check)
