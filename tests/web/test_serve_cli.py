"""`micobot serve` as a user starts it: a subprocess on a free port, and without the extra."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from tests.clirun import micobot

pytest.importorskip("uvicorn", reason="the web extra is not installed: pip install -e '.[web]'")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def test_serve_answers_on_127_0_0_1_and_stops(tmp_path: Path):
    port = free_port()
    command = [sys.executable, "-m", "micobot", "serve", "--port", str(port)]
    command += ["--log-dir", str(tmp_path / "logs"), "--max-sessions", "1"]
    child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for _ in range(100):
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/limits") as answer:
                    limits = json.load(answer)
                break
            except OSError:
                time.sleep(0.1)
        else:
            raise AssertionError("micobot serve did not answer")
        assert limits["max_sessions"] == 1
        assert limits["max_chars"] == 500
    finally:
        child.terminate()
        out, _ = child.communicate(timeout=20)
    assert f"http://127.0.0.1:{port}/" in out


def test_serve_without_the_web_extra_says_how_to_install_it(tmp_path: Path):
    blocker = tmp_path / "block"
    blocker.mkdir()
    (blocker / "sitecustomize.py").write_text(
        "import sys\nsys.modules['uvicorn'] = None\nsys.modules['fastapi'] = None\n"
    )
    env = {**os.environ, "PYTHONPATH": str(blocker), "COLUMNS": "200", "NO_COLOR": "1"}
    done = subprocess.run(
        [sys.executable, "-m", "micobot", "serve"],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
        check=False,
    )
    assert done.returncode == 1
    assert "pip install -e '.[web]'" in done.stderr


def test_serve_rejects_bad_flags():
    done = micobot("serve", "--port", "0")
    assert done.returncode == 2
    assert "--port" in done.stderr
