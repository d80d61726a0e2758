"""Benchmark the robot protocol: what one ``execute`` round trip over loopback adds to a turn.

Starts the reference driver (``micobot robot sim``) as its own process, connects a
:class:`~micobot.remote.RemoteRobot` to it over ``ws://127.0.0.1``, and times
``execute`` (send, the driver's attempt, its ``progress`` and ``outcome``, the answer
handed back) for the plan's steps, episode after episode (a new connection each). The
same steps through the simulator's in-process skills (:class:`SimulatedSkills`) are the
floor; the difference of the medians is what the socket, the JSON and the two processes
add. The target is under 5 ms.

    python benchmarks/robot.py              # 2000 round trips
    python benchmarks/robot.py --calls 500

Timings are wall-clock per call, median and 99th percentile; run on a quiet machine.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import threading
import time
from typing import Annotated

import numpy as np
import typer

from micobot.executors import SimulatedSkills
from micobot.remote import RemoteRobot
from micobot.taskfile import load_task

TARGET_MS = 5.0


def percentiles(seconds: list[float]) -> tuple[float, float]:
    ordered = sorted(seconds)
    p99 = ordered[min(len(ordered) - 1, round(0.99 * (len(ordered) - 1)))]
    return statistics.median(ordered) * 1e3, p99 * 1e3


def main(
    calls: Annotated[int, typer.Option(min=10, help="Round trips to time.")] = 2000,
    task: Annotated[str, typer.Option(help="The task.")] = "pour_package",
) -> None:
    the_task = load_task(task)
    steps = [s for s in the_task.steps if s.robot.success > 0]
    driver = subprocess.Popen(
        [sys.executable, "-m", "micobot", "robot", "sim", "--port", "0", "--task", task],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert driver.stdout is not None
        url = json.loads(driver.stdout.readline())["listening"]
        out = driver.stdout
        threading.Thread(target=lambda: out.read(), daemon=True).start()  # a line a call
        remote: list[float] = []
        while len(remote) < calls:
            with RemoteRobot(url, the_task) as robot:  # one episode: each step once
                for step in steps:
                    start = time.perf_counter()
                    robot.execute(step, 10.0)
                    remote.append(time.perf_counter() - start)
        local: list[float] = []
        skills = SimulatedSkills(the_task)
        skills.reset(np.random.default_rng(0))
        for i in range(calls):
            step = steps[i % len(steps)]
            start = time.perf_counter()
            skills.execute(step, 10.0)
            local.append(time.perf_counter() - start)
    finally:
        driver.terminate()
        driver.wait(timeout=10)
    r_med, r_p99 = percentiles(remote[:calls])
    l_med, l_p99 = percentiles(local)
    added = r_med - l_med
    print(
        f"execute over ws://127.0.0.1 : median {r_med:.3f} ms, p99 {r_p99:.3f} ms ({calls} calls)"
    )
    print(f"execute in process          : median {l_med:.4f} ms, p99 {l_p99:.4f} ms")
    verdict = "under" if added < TARGET_MS else "OVER"
    print(
        f"added by the protocol       : median {added:.3f} ms, {verdict} the {TARGET_MS:g} ms "
        f"target (ratio {added / TARGET_MS:.2f})"
    )


if __name__ == "__main__":
    typer.run(main)
