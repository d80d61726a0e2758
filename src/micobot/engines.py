"""Which engine does each language part: the offline engine, a language model, or a mix.

The parts are the meta-planner (``meta``), understanding (``nlu``), the robot's words
(``nlg``), p_H (``p_help``) and the simulated human's words (``human``). An
:class:`EngineChoice` says ``offline`` or ``llm`` for each; :class:`Engines` builds the
parts for a task around one :class:`~micobot.llm.client.LLMClient`, whose usage counts
the episode's calls, tokens and fall-backs. Every LLM part falls back to its offline
counterpart turn by turn, so an episode always completes.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from enum import StrEnum
from typing import TYPE_CHECKING

from micobot.dialog.phrasing import Generation
from micobot.errors import MicobotError
from micobot.helpfulness import HelpfulnessEstimator
from micobot.llm.client import LLMClient, Usage
from micobot.llm.settings import LLMSettings
from micobot.task import Task
from micobot.taskcache import BoundedCache, task_key

if TYPE_CHECKING:
    from micobot.dialog.understanding import OfflineParser
    from micobot.planner import Understanding
    from micobot.program.metaplanner import MetaPlanner
    from micobot.sim.humans import Phrasing

PARTS = ("meta", "nlu", "nlg", "p_help", "human")


class Engine(StrEnum):
    """What runs a language part."""

    OFFLINE = "offline"  # rules and templates: deterministic, no network
    LLM = "llm"  # a language model on an OpenAI-compatible server


ENGINES = tuple(e.value for e in Engine)


@dataclass(frozen=True)
class EngineChoice:
    """The engine of each language part (a name is taken for its :class:`Engine`)."""

    meta: Engine = Engine.OFFLINE
    nlu: Engine = Engine.OFFLINE
    nlg: Engine = Engine.OFFLINE
    p_help: Engine = Engine.OFFLINE
    human: Engine = Engine.OFFLINE

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, _engine(f.name, getattr(self, f.name)))

    @classmethod
    def of(cls, engine: str = "offline", **parts: str | None) -> EngineChoice:
        """Every part on ``engine``, except those given (``None``: as ``engine``).

        Raises:
            ValueError: for an unknown part or engine.
        """
        unknown = sorted(set(parts) - set(PARTS))
        if unknown:
            raise ValueError(f"unknown part '{unknown[0]}': the parts are {', '.join(PARTS)}")
        every = _engine("engine", engine)
        chosen = {p: every if parts.get(p) is None else _engine(p, parts[p]) for p in PARTS}
        return cls(**chosen)

    @classmethod
    def from_label(cls, label: str) -> EngineChoice:
        """The inverse of :meth:`label`.

        Raises:
            ValueError: for an unknown part or engine.
        """
        if "=" not in label:
            return cls.of(label)
        parts = dict(item.split("=", 1) for item in label.split(",") if item)
        return cls.of("offline", **parts)

    @property
    def uses_llm(self) -> bool:
        return any(getattr(self, p) is Engine.LLM for p in PARTS)

    def label(self) -> str:
        """``offline``, ``llm``, or the mix (``meta=llm,nlu=offline,...``)."""
        values = {getattr(self, p).value for p in PARTS}
        if len(values) == 1:
            return str(values.pop())
        return ",".join(f"{p}={getattr(self, p).value}" for p in PARTS)


def _engine(part: str, value: object) -> Engine:
    if value not in ENGINES:
        raise ValueError(f"{part}: '{value}' is not an engine; use offline or llm")
    return Engine(value)


_PARSERS: BoundedCache[OfflineParser] = BoundedCache(32)


def offline_parser(task: Task) -> OfflineParser:
    """The offline parser of ``task``, one per task content in a process: it keeps nothing
    between calls (its patterns are compiled from the task alone, and ``parse`` changes
    nothing; a test holds it to that), and compiling them cost 2.7 ms an episode."""
    from micobot.dialog.understanding import OfflineParser

    return _PARSERS.get(task_key(task), lambda: OfflineParser(task))


@dataclass(frozen=True)
class RobotParts:
    """The language parts of MICoBot's policy that an engine replaces (``None``: the
    offline part; the offline parser is the process's shared one, :func:`offline_parser`)."""

    parser: Understanding | None = None
    estimator: HelpfulnessEstimator | None = None
    meta: MetaPlanner | None = None
    fallback_meta: MetaPlanner | None = None
    generation: Generation | None = None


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

    def robot_parts(self, task: Task) -> RobotParts:
        """The parts of :class:`~micobot.robot.MicobotPolicy` on the language model."""
        c = self.choice
        parser: Understanding | None = None
        estimator: HelpfulnessEstimator | None = None
        meta: MetaPlanner | None = None
        fallback_meta: MetaPlanner | None = None
        if c.nlu is Engine.LLM:
            from micobot.llm.understanding import LLMParser

            parser = LLMParser(task, self.client, fallback=offline_parser(task))
        else:
            parser = offline_parser(task)
        if c.p_help is Engine.LLM:
            from micobot.llm.helpfulness import LLMHelpfulness

            estimator = LLMHelpfulness(self.client)
        if c.meta is Engine.LLM:
            from micobot.llm.metaplanner import CountedFallback, LLMMetaPlanner
            from micobot.program.metaplanner import OfflineMetaPlanner

            meta = LLMMetaPlanner(task, self.client)
            fallback_meta = CountedFallback(OfflineMetaPlanner(), self.client)
        generation = self.generation(task) if c.nlg is Engine.LLM else None
        return RobotParts(parser, estimator, meta, fallback_meta, generation)

    def generation(self, task: Task) -> Generation:
        """The robot's words for ``task``."""
        if self.choice.nlg is not Engine.LLM:
            from micobot.dialog.phrasing import TemplateGeneration

            return TemplateGeneration(task)
        from micobot.llm.generation import LLMGeneration

        return LLMGeneration(task, self.client)

    def human_phrasing(self) -> Phrasing | None:
        """The simulated human's ``phrasing`` hook (``None``: templates)."""
        if self.choice.human is not Engine.LLM:
            return None
        from micobot.llm.human import LLMHumanPhrasing

        return LLMHumanPhrasing(self.client)
