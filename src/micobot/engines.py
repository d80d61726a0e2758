"""Which engine does each language part: the offline engine, a language model, or a mix.

The parts are the meta-planner (``meta``), understanding (``nlu``), the robot's words
(``nlg``), p_H (``p_help``) and the simulated human's words (``human``). An
:class:`EngineChoice` says ``offline`` or ``llm`` for each; :class:`Engines` builds the
parts for a task around one :class:`~micobot.llm.client.LLMClient`, whose usage counts
the episode's calls, tokens and fall-backs. Every LLM part falls back to its offline
counterpart turn by turn, so an episode always completes.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any

from micobot.errors import MicobotError
from micobot.llm.client import LLMClient, Usage
from micobot.llm.settings import LLMSettings

PARTS = ("meta", "nlu", "nlg", "p_help", "human")
ENGINES = ("offline", "llm")


@dataclass(frozen=True)
class EngineChoice:
    """``offline`` or ``llm`` for each language part."""

    meta: str = "offline"
    nlu: str = "offline"
    nlg: str = "offline"
    p_help: str = "offline"
    human: str = "offline"

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value not in ENGINES:
                raise ValueError(f"{f.name}: '{value}' is not an engine; use offline or llm")

    @classmethod
    def of(cls, engine: str = "offline", **parts: str | None) -> EngineChoice:
        """Every part on ``engine``, except those given (``None``: as ``engine``)."""
        choice = cls(**dict.fromkeys(PARTS, engine))
        return replace(choice, **{k: v for k, v in parts.items() if v is not None})

    @classmethod
    def from_label(cls, label: str) -> EngineChoice:
        """The inverse of :meth:`label`.

        Raises:
            ValueError: for an unknown part or engine.
        """
        if "=" not in label:
            return cls.of(label)
        parts = dict(item.split("=", 1) for item in label.split(",") if item)
        unknown = sorted(set(parts) - set(PARTS))
        if unknown:
            raise ValueError(f"unknown part '{unknown[0]}': the parts are {', '.join(PARTS)}")
        return cls(**parts)

    @property
    def uses_llm(self) -> bool:
        return any(getattr(self, p) == "llm" for p in PARTS)

    def label(self) -> str:
        """``offline``, ``llm``, or the mix (``meta=llm,nlu=offline,...``)."""
        values = {getattr(self, p) for p in PARTS}
        if len(values) == 1:
            return str(values.pop())
        return ",".join(f"{p}={getattr(self, p)}" for p in PARTS)


class Engines:
    """The language parts of one set-up, built on one client.

    Args:
        choice: Which engine each part uses.
        settings: The language model's settings; needed when any part (or the ``llm``
            method) uses it.
    """

    def __init__(
        self, choice: EngineChoice | None = None, settings: LLMSettings | None = None
    ) -> None:
        self.choice = choice or EngineChoice()
        self.settings = settings
        self._client: LLMClient | None = None
        if self.choice.uses_llm:
            self.client  # noqa: B018 - fail early on missing settings

    @property
    def client(self) -> LLMClient:
        """The client (made on first use).

        Raises:
            MicobotError: when no settings were given.
        """
        if self._client is None:
            if self.settings is None:
                raise MicobotError("the LLM engine needs its settings (docs/llm.md)")
            self._client = LLMClient(self.settings)
        return self._client

    @property
    def usage(self) -> Usage | None:
        return self._client.usage if self._client is not None else None

    @property
    def meter(self) -> LLMClient | None:
        """What :func:`~micobot.sim.runner.run_episode` resets and reads each episode (the
        client: its usage, and its breaker, closed again at the start of an episode)."""
        return self._client

    def policy_parts(self, task: Any) -> dict[str, Any]:
        """Keyword arguments for :class:`~micobot.sim.policies.MicobotPolicy`."""
        c = self.choice
        parts: dict[str, Any] = {}
        if c.nlu == "llm":
            from micobot.llm.understanding import LLMParser

            parts["parser"] = LLMParser(task, self.client)
        if c.p_help == "llm":
            from micobot.llm.helpfulness import LLMHelpfulness

            parts["estimator"] = LLMHelpfulness(self.client)
        if c.meta == "llm":
            from micobot.llm.metaplanner import CountedFallback, LLMMetaPlanner
            from micobot.program.metaplanner import OfflineMetaPlanner

            parts["meta"] = LLMMetaPlanner(task, self.client)
            parts["fallback_meta"] = CountedFallback(OfflineMetaPlanner(), self.client)
        if c.nlg == "llm":
            parts["generation"] = self.generation(task)
        return parts

    def generation(self, task: Any) -> Any:
        """The robot's words (:class:`~micobot.dialog.phrasing.Generation`) for ``task``."""
        if self.choice.nlg != "llm":
            from micobot.dialog.phrasing import TemplateGeneration

            return TemplateGeneration(task)
        from micobot.llm.generation import LLMGeneration

        return LLMGeneration(task, self.client)

    def human_phrasing(self) -> Any:
        """The simulated human's ``phrasing`` hook (``None``: templates)."""
        if self.choice.human != "llm":
            return None
        from micobot.llm.human import LLMHumanPhrasing

        return LLMHumanPhrasing(self.client)
