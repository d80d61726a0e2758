"""Where the language model is and how it is called: flags, a config file, the environment.

Precedence, highest first: what the caller passes (command-line flags), the environment
(``MICOBOT_LLM_BASE_URL``, ``MICOBOT_LLM_MODEL``, ``MICOBOT_LLM_API_KEY``, falling back to
``OPENAI_API_KEY``, and ``MICOBOT_LLM_TIMEOUT``), a YAML config file (``--llm-config``, or
``MICOBOT_LLM_CONFIG``), then the defaults below.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from micobot.errors import LLMConfigError
from micobot.yamldata import load_yaml


class LLMSettings(BaseModel):
    """How to reach and call an OpenAI-compatible chat-completions server.

    Attributes:
        base_url: The server's ``/v1`` address (OpenAI, vLLM, Ollama, llama.cpp's server).
        model: The model name the server knows.
        api_key: Sent as the bearer token; local servers accept any value.
        timeout_s: Seconds the server may stay silent within one HTTP request (the
            ``openai`` client's default is 600 s, far too long for a turn of dialog). It is
            an inactivity timeout: a server that drips a byte a second never trips it,
            which is what ``deadline_s`` is for.
        deadline_s: Wall-clock seconds one question may take, whatever the server sends
            (a slow drip, a never-ending body), the client's retries included; ``None``:
            ``(timeout_s + 1) * (max_retries + 1)``, a second per try for the client's
            backoff (93 s with the defaults).
        max_retries: Retries of one request on a connection error, a timeout, HTTP 429 or
            5xx, with the client's exponential backoff (honouring ``Retry-After``).
        max_tokens: The answer's length limit, always sent.
        temperature: Sampling temperature (0: as repeatable as the server allows).
        seed: Sent to servers that support seeded sampling.
        tries: Answers asked for per question when one fails validation (1 + re-queries).
        breaker_after: After this many failed requests in a row, stop calling the server
            for ``breaker_cooldown_s`` and use the offline engine (so a dead server costs a
            few timeouts, not one per turn).
        breaker_cooldown_s: How long the breaker stays open. Its state lasts as long as
            the client: across the episodes of a run or of a sweep's worker, so a dead
            server costs ``breaker_after`` deadlines once, not once per episode.
        cache_dir: A folder for the on-disk response cache (``None``: no cache).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    base_url: str = "http://127.0.0.1:11434/v1"
    model: str = "llama3.1:8b"
    api_key: str = Field(default="not-needed", repr=False)
    timeout_s: float = Field(default=30.0, gt=0, le=600)
    deadline_s: float | None = Field(default=None, gt=0, le=3600)
    max_retries: int = Field(default=2, ge=0, le=10)
    max_tokens: int = Field(default=512, ge=16, le=32768)
    temperature: float = Field(default=0.0, ge=0, le=2)
    seed: int | None = 0
    tries: int = Field(default=3, ge=1, le=10)
    breaker_after: int = Field(default=3, ge=1)
    breaker_cooldown_s: float = Field(default=60.0, ge=0)
    cache_dir: Path | None = None

    @property
    def request_deadline_s(self) -> float:
        """The wall-clock limit of one question (``deadline_s`` or its default)."""
        if self.deadline_s is not None:
            return self.deadline_s
        return (self.timeout_s + 1.0) * (self.max_retries + 1)

    @field_validator("base_url")
    @classmethod
    def _an_http_address(cls, value: str) -> str:
        try:
            parts = urlsplit(value)
            parts.port  # noqa: B018 - raises for a bad port
        except ValueError as exc:
            raise ValueError(f"not a URL ({exc}); e.g. http://127.0.0.1:11434/v1") from None
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise ValueError("use an http:// or https:// address, e.g. http://127.0.0.1:11434/v1")
        return value

    @field_validator("api_key")
    @classmethod
    def _printable_ascii(cls, value: str) -> str:
        if not value.isascii() or not value.isprintable():
            raise ValueError("the API key has characters an HTTP header cannot carry")
        return value

    @field_validator("cache_dir")
    @classmethod
    def _home(cls, value: Path | None) -> Path | None:
        return value.expanduser() if value is not None else None


_ENV = {
    "MICOBOT_LLM_BASE_URL": "base_url",
    "MICOBOT_LLM_MODEL": "model",
    "MICOBOT_LLM_API_KEY": "api_key",
    "MICOBOT_LLM_TIMEOUT": "timeout_s",
}


def load_settings(
    overrides: Mapping[str, Any] | None = None,
    *,
    config: Path | None = None,
    environ: Mapping[str, str] | None = None,
) -> LLMSettings:
    """The settings from ``overrides`` (``None`` values ignored), the environment, a file.

    Raises:
        LLMConfigError: naming the file or variable and the field, for a bad value.
    """
    env = os.environ if environ is None else environ
    values: dict[str, Any] = {}
    path = config or (Path(env["MICOBOT_LLM_CONFIG"]) if env.get("MICOBOT_LLM_CONFIG") else None)
    if path is not None:
        values.update(_read_config(path))
    if env.get("OPENAI_API_KEY"):
        values["api_key"] = env["OPENAI_API_KEY"]
    for var, name in _ENV.items():
        if env.get(var):
            values[name] = env[var]
    values.update({k: v for k, v in (overrides or {}).items() if v is not None})
    try:
        return LLMSettings(**values)
    except ValidationError as exc:
        first = exc.errors()[0]
        field = ".".join(str(p) for p in first["loc"])
        source = f"{path}" if path is not None and field in _read_config(path) else "settings"
        raise LLMConfigError(
            f"{source}: {field}: {first['msg']}. Fix: see `micobot run --help` and docs/llm.md"
        ) from None


def _read_config(path: Path) -> dict[str, Any]:
    try:
        data = load_yaml(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise LLMConfigError(f"{path}: cannot read the LLM config ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise LLMConfigError(f"{path}: not valid YAML ({exc})") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise LLMConfigError(f"{path}: the LLM config must be a mapping of settings")
    allowed = set(LLMSettings.model_fields)
    unknown = sorted(str(k) for k in data if k not in allowed)
    if unknown:
        raise LLMConfigError(
            f"{path}: unknown setting {unknown[0]!r}. Fix: use one of {', '.join(sorted(allowed))}"
        )
    return {str(k): v for k, v in data.items()}
