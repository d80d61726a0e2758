"""The LLM engine: an OpenAI-compatible client and the language-model parts built on it."""

from __future__ import annotations

from micobot.llm.client import (
    AnswerError,
    EngineUnavailable,
    LLMClient,
    LLMError,
    ResponseCache,
    Usage,
)
from micobot.llm.settings import LLMConfigError, LLMSettings, load_settings

__all__ = [
    "AnswerError",
    "EngineUnavailable",
    "LLMClient",
    "LLMConfigError",
    "LLMError",
    "LLMSettings",
    "ResponseCache",
    "Usage",
    "load_settings",
]
