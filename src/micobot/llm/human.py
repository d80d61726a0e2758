"""A simulated person's words from a language model, in their mood.

What the person does (accept or refuse, volunteer, ask, split) is drawn by the simulation
from the hidden ``p_help`` and ``initiative``, exactly as for the offline human; the model
is told the decision and words it (the ``human`` prompt). A model asked to both choose
and word does not keep to a probability, and the benchmark needs people whose
helpfulness is what the sweep says; so the acceptance rate follows ``p_help`` by
construction and the tests measure it through the HTTP path.
"""

from __future__ import annotations

from collections.abc import Mapping

from micobot.llm.answers import spoken_line
from micobot.llm.client import LanguageModelError, LLMClient
from micobot.llm.prompts import prompt


class LLMHumanPhrasing:
    """The :data:`~micobot.sim.humans.Phrasing` hook of a simulated human, by a model.

    An invalid line is fed back; after the client's tries (or with the server down) it
    returns ``None``, and the human says the template's line; the fall-back is counted.
    """

    part = "human"

    def __init__(self, client: LLMClient) -> None:
        self.client = client

    def __call__(self, request: Mapping[str, str]) -> str | None:
        try:
            return self.client.ask(self.part, prompt("human").messages(dict(request)), spoken_line)
        except LanguageModelError as exc:
            self.client.usage.fallback(self.part, str(exc))
            return None
