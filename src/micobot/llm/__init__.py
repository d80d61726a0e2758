"""The LLM engine: an OpenAI-compatible client and the language-model parts built on it."""

from __future__ import annotations

from micobot.errors import LLMConfigError
from micobot.llm.client import (
    AnswerError,
    EngineUnavailable,
    LanguageModelError,
    LLMClient,
    ResponseCache,
    Usage,
)
from micobot.llm.settings import LLMSettings, load_settings

__all__ = [
    "AnswerError",
    "EngineUnavailable",
    "LLMClient",
    "LLMConfigError",
    "LLMSettings",
    "LanguageModelError",
    "ResponseCache",
    "Usage",
    "load_settings",
]
