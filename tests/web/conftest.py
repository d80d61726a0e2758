"""Fixtures for the browser demo's tests: an app with its own session store and log folder."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

pytest.importorskip("fastapi", reason="the web extra is not installed: pip install -e '.[web]'")

from fastapi.testclient import TestClient

from micobot.web import SessionSettings, SessionStore, create_app


class FakeClock:
    """A monotonic clock that moves only when a test says so."""

    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def clock() -> FakeClock:
    return FakeClock()


@pytest.fixture
def make_client(tmp_path: Path, clock: FakeClock) -> Iterator[Callable[..., TestClient]]:
    """Build a TestClient over a fresh store; every store is closed at the end of the test."""
    clients: list[TestClient] = []

    def make(**overrides: object) -> TestClient:
        settings = SessionSettings(log_dir=tmp_path / "logs", **overrides)  # type: ignore[arg-type]
        store = SessionStore(settings, clock=clock)
        client = TestClient(create_app(store=store))
        client.__enter__()
        clients.append(client)
        return client

    yield make
    for client in clients:
        client.__exit__(None, None, None)


@pytest.fixture
def client(make_client: Callable[..., TestClient]) -> TestClient:
    return make_client()
