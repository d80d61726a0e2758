"""p_H from a language model, with the offline Beta–sentiment estimate as its fall-back."""

from __future__ import annotations

from typing import Any

from micobot.dialog.acts import HumanAct
from micobot.helpfulness import HIGH, LOW, BetaSentimentHelpfulness, HelpfulnessEstimator
from micobot.llm.answers import HelpAnswer, read
from micobot.llm.client import LanguageModelError, LLMClient
from micobot.llm.prompts import prompt

WINDOW = 12  # the person's latest lines the model sees


class LLMHelpfulness:
    """Asks the model, after each human line, for the probability that the person agrees
    to the next request (the ``helpfulness`` prompt). The offline estimator runs beside
    it on the same lines; its estimate is used for a turn the model gives no valid number.
    The estimate is clipped to [0.02, 0.98] like the offline one."""

    part = "p_help"

    def __init__(self, client: LLMClient, fallback: HelpfulnessEstimator | None = None) -> None:
        self.client = client
        self.fallback = fallback or BetaSentimentHelpfulness()
        self.history: list[float] = []
        self._said: list[dict[str, Any]] = []
        self._p = 0.5
        self.reset()

    def reset(self) -> None:
        self.fallback.reset()
        self.history, self._said = [], []
        self._p = self.fallback.p_help

    @property
    def p_help(self) -> float:
        return self._p

    def observe(
        self, act: HumanAct, sentiment: float, *, answered_request: bool, text: str = ""
    ) -> float:
        offline = self.fallback.observe(
            act, sentiment, answered_request=answered_request, text=text
        )
        self._said.append(
            {"act": act.value, "answered_request": answered_request, "text": text[:500]}
        )
        messages = prompt("helpfulness").messages({"said": self._said[-WINDOW:]})
        try:
            p = self.client.ask(self.part, messages, lambda a: read(HelpAnswer, a).p_help)
        except LanguageModelError as exc:
            self.client.usage.fallback(self.part, str(exc))
            p = offline
        self._p = min(HIGH, max(LOW, p))
        self.history.append(self._p)
        return self._p
