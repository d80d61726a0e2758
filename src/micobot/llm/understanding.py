"""Language understanding by a language model, with the offline parser as its fall-back."""

from __future__ import annotations

from collections.abc import Sequence

from micobot.dialog.acts import HumanAct
from micobot.dialog.understanding import UNCLEAR_BELOW, OfflineParser, Parse
from micobot.llm.answers import ParseAnswer, read, steps_in_range
from micobot.llm.client import AnswerError, LanguageModelError, LLMClient
from micobot.llm.prompts import prompt, task_objects, task_steps
from micobot.task import Task

MAX_UTTERANCE = 1000


class LLMParser:
    """Reads an utterance's act and steps with the ``understand`` prompt.

    The answer carries the model's confidence (1 when it gives none); below
    :data:`~micobot.dialog.understanding.UNCLEAR_BELOW` the act is ``unclear``, as the
    offline parser's is. Sentiment is VADER's, as in the offline parser. An answer that
    names no act, a step that does not exist or one already done is fed back; after the
    client's tries, or if the server is down, the offline parser's reading is used and
    the fall-back counted.
    Never raises.
    """

    part = "nlu"

    def __init__(
        self, task: Task, client: LLMClient, fallback: OfflineParser | None = None
    ) -> None:
        self.task, self.client = task, client
        self.fallback = fallback or OfflineParser(task)
        self._steps = task_steps(task)
        self._objects = task_objects(task)

    def parse(self, text: str, *, pending: Sequence[int] = (), next_step: int = 0) -> Parse:
        data = {
            "steps": self._steps,
            "objects": self._objects,
            "pending": [s + 1 for s in pending],
            "next_step": next_step + 1,
            "utterance": text[:MAX_UTTERANCE],
        }
        n, also = len(self.task.steps), set(pending)

        def check(answer: str) -> Parse:
            parsed = read(ParseAnswer, answer)
            robot = steps_in_range(parsed.robot_steps, n, next_step, also)
            human = steps_in_range(parsed.human_steps, n, next_step, also)
            if set(robot) & set(human):
                both = ", ".join(str(s + 1) for s in sorted(set(robot) & set(human)))
                raise AnswerError(f"step {both} cannot go to both the robot and the person")
            act = parsed.act if parsed.confidence >= UNCLEAR_BELOW else HumanAct.UNCLEAR
            return Parse(act, robot, human, self.fallback.sentiment(text), parsed.confidence)

        try:
            return self.client.ask(self.part, prompt("understand").messages(data), check)
        except LanguageModelError as exc:
            self.client.usage.fallback(self.part, str(exc))
            return self.fallback.parse(text, pending=pending, next_step=next_step)
