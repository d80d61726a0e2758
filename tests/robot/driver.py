"""Starting ``micobot robot sim`` as its own process, as a robotics user does."""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field


@dataclass
class Driver:
    """A running reference driver: its address and what it has printed so far."""

    process: subprocess.Popen[str]
    url: str
    lines: list[str] = field(default_factory=list)
    _queue: queue.Queue[str] = field(default_factory=queue.Queue)

    def wait_for(self, text: str, timeout: float = 20.0) -> str:
        """The first printed line containing ``text`` (waits for it)."""
        deadline = time.monotonic() + timeout
        for line in self.lines:
            if text in line:
                return line
        while time.monotonic() < deadline:
            try:
                line = self._queue.get(timeout=0.05)
            except queue.Empty:
                continue
            if text in line:
                return line
        raise AssertionError(f"the driver never printed {text!r}; it printed {self.lines}")

    def output(self) -> list[str]:
        """Every line printed so far (after a short settle)."""
        time.sleep(0.1)
        return list(self.lines)


@contextmanager
def sim_driver(*args: str) -> Iterator[Driver]:
    """``python -m micobot robot sim --port 0 ARGS`` in a subprocess, stopped afterwards."""
    env = {**os.environ, "COLUMNS": "200", "NO_COLOR": "1"}
    process = subprocess.Popen(
        [sys.executable, "-m", "micobot", "robot", "sim", "--port", "0", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )
    assert process.stdout is not None
    first = process.stdout.readline()
    try:
        url = json.loads(first)["listening"]
    except (ValueError, KeyError):
        process.kill()
        rest = process.stdout.read()
        raise AssertionError(f"the driver did not start: {first}{rest}") from None
    driver = Driver(process, url)

    def pump() -> None:
        assert process.stdout is not None
        for line in process.stdout:
            driver.lines.append(line.rstrip("\n"))
            driver._queue.put(line)

    reader = threading.Thread(target=pump, daemon=True)
    reader.start()
    try:
        yield driver
    finally:
        if process.poll() is None:
            process.terminate()
            try:
                process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        reader.join(timeout=2)
