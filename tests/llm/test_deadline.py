"""A wall-clock deadline per question, whatever a server sends; a breaker that lasts a run.

The hostile servers here are raw sockets on 127.0.0.1 that drip a byte at a time: past
any inactivity timeout, never past a deadline. Each stops by itself after ``DRIP_FOR_S``.
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

import pytest

from micobot.engines import EngineChoice, Engines
from micobot.errors import EngineUnavailable
from micobot.llm import LLMClient
from micobot.methods import build
from micobot.sim import Collaboration, HumanProfile, OfflineHuman, layout_task, run_episode
from micobot.task import Task
from tests.llm.conftest import fast
from tests.llm.server import Reply, serve

QUESTION = [{"role": "user", "content": "Say ok."}]
DRIP_EVERY_S = 0.1
DRIP_FOR_S = 8.0
DEADLINE_S = 1.0

HEAD = b"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n"


@contextmanager
def drip(what: str) -> Iterator[str]:
    """A server that answers every connection one byte per ``DRIP_EVERY_S``: its headers
    (``"headers"``), or whole headers then a chunked body that never ends (``"body"``)."""
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(8)
    listener.settimeout(0.2)
    stop = threading.Event()

    def handle(conn: socket.socket) -> None:
        with conn:
            conn.settimeout(1.0)
            try:
                conn.recv(65536)
                if what == "body":
                    conn.sendall(HEAD)
                    payload = b"1\r\n \r\n" * 10_000
                else:
                    payload = HEAD * 1000
                end = time.monotonic() + DRIP_FOR_S
                for byte in payload:
                    if stop.is_set() or time.monotonic() > end:
                        return
                    conn.sendall(bytes([byte]))
                    time.sleep(DRIP_EVERY_S)
            except OSError:
                return

    def accept() -> None:
        while not stop.is_set():
            try:
                conn, _ = listener.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            threading.Thread(target=handle, args=(conn,), daemon=True).start()

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{listener.getsockname()[1]}/v1"
    finally:
        stop.set()
        thread.join(2)
        listener.close()


@pytest.mark.parametrize("what", ["body", "headers"])
def test_a_slow_drip_server_is_given_up_at_the_deadline(what):
    with drip(what) as url:
        client = LLMClient(fast(url, timeout_s=2.0, deadline_s=DEADLINE_S))
        start = time.monotonic()
        with pytest.raises(EngineUnavailable, match="deadline"):
            client.complete("test", QUESTION)
        elapsed = time.monotonic() - start
    print(f"slow drip ({what}): gave up after {elapsed:.2f} s, deadline {DEADLINE_S} s")
    assert DEADLINE_S * 0.9 <= elapsed < DEADLINE_S + 0.5
    assert client.usage.failures == 1


def test_the_default_deadline_covers_every_try():
    settings = fast("http://127.0.0.1:1/v1", timeout_s=3.0, max_retries=2)
    assert settings.request_deadline_s == 12.0
    assert fast("http://127.0.0.1:1/v1", deadline_s=4.0).request_deadline_s == 4.0


def test_after_a_deadline_the_same_client_answers_the_next_question():
    replies = iter([Reply("late", delay_s=1.5), Reply("ok")])
    with serve(lambda body: next(replies)) as server:
        client = LLMClient(fast(server.base_url, timeout_s=5.0, deadline_s=0.3))
        with pytest.raises(EngineUnavailable, match="deadline"):
            client.complete("test", QUESTION)
        assert client.complete("test", [{"role": "user", "content": "Again."}]) == "ok"


def test_the_breaker_outlives_the_episode_within_a_run(task: Task):
    with serve(lambda body: Reply("late", delay_s=1.0)) as server:
        engines = Engines(
            EngineChoice.of("llm"),
            fast(server.base_url, deadline_s=0.3, breaker_after=3, breaker_cooldown_s=600),
        )
        policy = build("micobot", task, HumanProfile(), engines=engines).policy
        sim = Collaboration(task, layout_task(task), OfflineHuman(HumanProfile(p_help=1.0)))
        start = time.monotonic()
        for seed in range(3):
            s = run_episode(sim, policy, seed, meter=engines.meter).summary
            assert s["steps_completed"] >= 1
        elapsed = time.monotonic() - start
    assert len(server.requests) == 3  # three deadlines in the whole run, not per episode
    assert elapsed < 3 * 0.3 + 10
    assert engines.client.breaker_open
