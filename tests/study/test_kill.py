"""`kill -9` of a running study server mid-trial loses nothing answered, and resumes."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import httpx
import pytest

pytest.importorskip("uvicorn", reason="the web extra is not installed")

from tests.study.conftest import SMALL

SECRET = "kill-test-secret-123"
ROOT = Path(__file__).resolve().parents[2]


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start(design: Path, db: Path, port: int, logs: Path) -> subprocess.Popen[bytes]:
    env = {**os.environ, "MICOBOT_STUDY_SECRET": SECRET, "PYTHONPATH": str(ROOT / "src")}
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "micobot",
            "study",
            "serve",
            "--design",
            str(design),
            "--db",
            str(db),
            "--port",
            str(port),
            "--log-dir",
            str(logs),
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    for _ in range(300):
        try:
            httpx.get(f"http://127.0.0.1:{port}/experimenter", timeout=1)
            return process
        except httpx.TransportError:
            if process.poll() is not None:
                message = process.stderr.read().decode() if process.stderr else "died"
                raise AssertionError(message) from None
            time.sleep(0.1)
    process.kill()
    raise AssertionError("the study server did not start")


def _advance(client: httpx.Client, code: str, lines: int) -> dict[str, Any]:
    """Say ``lines`` lines (approving gates on the way); return the state."""
    auth = {"Authorization": f"Bearer {SECRET}"}
    state: dict[str, Any] = client.get(f"/api/p/{code}").json()
    said = 0
    for _ in range(60):
        trial = state["trial"]
        if trial["waiting_for_experimenter"]:
            gate = client.get("/api/experimenter/overview", headers=auth).json()["gates"][0]
            client.post(
                "/api/experimenter/gate", json={"trial": gate["trial"], "allow": True}, headers=auth
            )
            state = client.get(f"/api/p/{code}").json()
        elif trial["phase"] == "your_turn":
            if said == lines:
                return state
            state = client.post(f"/api/p/{code}/say", json={"text": "Sure, I can do that."}).json()
            said += 1
        else:
            state = client.get(f"/api/p/{code}").json()
        if state["stage"] != "trial":
            return dict(state)
    raise AssertionError(state)


def test_kill_9_mid_trial_loses_no_answer_and_resumes(tmp_path: Path):
    design = tmp_path / "small.yaml"
    design.write_text(SMALL, encoding="utf-8")
    db, logs, port = tmp_path / "s.db", tmp_path / "logs", _port()
    server = _start(design, db, port, logs)
    try:
        with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=30) as client:
            auth = {"Authorization": f"Bearer {SECRET}"}
            code = client.post("/api/experimenter/participants", headers=auth).json()["code"]
            client.post(f"/api/p/{code}/consent", json={"agree": True})
            client.post(f"/api/p/{code}/start", json={"position": 1})
            state = _advance(client, code, 1)
            assert state["stage"] == "trial"
            before = state["trial"]["transcript"]
            server.send_signal(signal.SIGKILL)
            server.wait(timeout=10)
            server = _start(design, db, port, logs)
            after = client.get(f"/api/p/{code}").json()
            assert after["stage"] == "trial"
            assert after["trial"]["phase"] == "your_turn"
            assert after["trial"]["transcript"] == before
            state = _advance(client, code, 100)
            assert state["stage"] == "questionnaire"
            answers = {"satisfaction": 5, "communication": 4, "help_amount": 3, "limitations": 2}
            client.post(f"/api/p/{code}/answers", json={"position": 1, "answers": answers})
            server.send_signal(signal.SIGKILL)
            server.wait(timeout=10)
            server = _start(design, db, port, logs)
            resumed = client.get(f"/api/p/{code}").json()
            assert (resumed["stage"], resumed["position"]) == ("instructions", 2)
    finally:
        server.kill()
        server.wait(timeout=10)
    from micobot.study.store import Store

    store = Store(db)
    stored = {a.item: a.value for a in store.answers()}
    assert stored == answers
    store.close()
