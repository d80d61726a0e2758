"""Fixtures for the LLM engine's tests: a scripted server and clients pointed at it."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from micobot.llm import LLMClient, LLMSettings
from micobot.task import Task
from micobot.taskfile import load_task
from tests.llm.server import Faithful, Reply, Server, serve


@pytest.fixture(scope="module")
def task() -> Task:
    return load_task("pour_package")


def fast(base_url: str, **changes: Any) -> LLMSettings:
    """Settings for tests: short timeouts, no client retries unless asked, seeded."""
    values: dict[str, Any] = {
        "base_url": base_url,
        "model": "test-model",
        "timeout_s": 2.0,
        "max_retries": 0,
        "breaker_after": 3,
    }
    values.update(changes)
    return LLMSettings(**values)


@pytest.fixture
def faithful(task: Task) -> Iterator[Server]:
    with serve(Faithful(task)) as server:
        yield server


@pytest.fixture
def client(faithful: Server) -> LLMClient:
    return LLMClient(fast(faithful.base_url))


def closed_port() -> str:
    """An address where nothing listens."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    return f"http://127.0.0.1:{port}/v1"


__all__ = ["Path", "Reply", "closed_port", "fast"]
