"""Simulated episodes per second: MICoBot (or any method) over the paper's 8 human settings.

The paper's simulation table is 8 methods x 8 human settings (mood positive/negative x
p_help 0, 0.3, 0.7, 1.0) x 10 trials = 640 episodes on Task 1. This script plays 640
episodes of one method per task, as a sweep plays them (``bench.sweep.run_job``: the
method's robot, the calibrated person, the offline engine, no rendering, no log), in one
process and then in worker processes that are already started, and prints episodes per
second per task.

Then the target's own measure, end to end: the command
``micobot bench --task pour_package --methods micobot --trials 80 --workers 2`` (640
episodes, process start-up and the written tables included), ``--runs`` times in fresh
interpreters, alternating with the same command under ``--against SRC`` (another
checkout's ``src``) when given.

    python benchmarks/episodes.py
    python benchmarks/episodes.py --tasks pour_package --against /path/to/old/src --runs 3

Target (issue 19): MICoBot's 640 episodes of Task 1 under 2.5 s end to end with 2 workers.
"""

from __future__ import annotations

import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Annotated

import typer
from table import time_command  # the same timing of a whole command, under any src

from micobot.bench.sweep import Job, plan_sweep, run_job
from micobot.taskfile import builtin_tasks

TARGET_S = 2.5
HERE = Path(__file__).resolve().parents[1] / "src"


def run_chunk(jobs: list[Job]) -> int:
    """Play ``jobs`` here; return how many succeeded."""
    return sum(bool(run_job(job)["summary"]["success"]) for job in jobs)


def end_to_end(src: Path, method: str, trials: int, workers: int) -> float:
    """Seconds for the whole ``micobot bench`` command on Task 1 under ``src``."""
    args = ["bench", "--task", "pour_package", "--methods", method, "--trials", str(trials)]
    return time_command([*args, "--workers", str(workers), "--json"], src)


def main(
    episodes: Annotated[int, typer.Option(help="Episodes per task (a multiple of 8).")] = 640,
    method: Annotated[str, typer.Option(help="The method whose episodes are played.")] = "micobot",
    tasks: Annotated[list[str] | None, typer.Option(help="Tasks (default: all built-in).")] = None,
    workers: Annotated[int, typer.Option(help="Worker processes for the parallel run.")] = 2,
    runs: Annotated[int, typer.Option(help="End-to-end runs of each code version.")] = 3,
    against: Annotated[
        Path | None, typer.Option(help="Another checkout's src, timed end to end alongside.")
    ] = None,
) -> None:
    trials = max(1, episodes // 8)
    print(f"{trials * 8} episodes of {method} per task over the 8 human settings\n")
    print(f"| task | 1 process: s | episodes/s | {workers} workers: s | episodes/s | speed-up |")
    print("|---|---:|---:|---:|---:|---:|")
    with ProcessPoolExecutor(workers) as pool:
        warm = plan_sweep(["pour_package"], [method], trials=1)[:workers]
        list(pool.map(run_chunk, [[j] for j in warm]))  # start the workers and their sandboxes
        run_chunk(warm[:1])
        for name in tasks or builtin_tasks():
            jobs = plan_sweep([name], [method], trials=trials)
            t0 = time.perf_counter()
            run_chunk(jobs)
            serial = time.perf_counter() - t0
            shares = [jobs[i::workers] for i in range(workers)]
            t0 = time.perf_counter()
            list(pool.map(run_chunk, shares))
            parallel = time.perf_counter() - t0
            n = len(jobs)
            print(
                f"| {name} | {serial:.2f} | {n / serial:.0f} | {parallel:.2f} | "
                f"{n / parallel:.0f} | {serial / parallel:.2f}× |",
                flush=True,
            )
    versions = {"this": HERE} | ({"before": against.resolve()} if against else {})
    times: dict[str, list[float]] = {v: [] for v in versions}
    for _ in range(runs):
        for name, src in versions.items():
            times[name].append(end_to_end(src, method, trials, workers))
    print(
        f"\n`micobot bench --task pour_package --methods {method} --trials {trials} "
        f"--workers {workers}`, end to end, {runs} runs each, alternating\n"
    )
    print("| code | median | runs |")
    print("|---|---:|---|")
    for name, src in versions.items():
        t = times[name]
        each = ", ".join(f"{x:.2f}" for x in t)
        print(f"| {name} ({src}) | {statistics.median(t):.2f} s | {each} |")
    this = statistics.median(times["this"])
    if against:
        print(f"\nthis / before: {this / statistics.median(times['before']):.2f}")
    met = this < TARGET_S
    print(
        f"\ntarget: {trials * 8} episodes of Task 1 under {TARGET_S} s with {workers} workers: "
        f"{this:.2f} s, {'met' if met else 'NOT met'}"
    )


if __name__ == "__main__":
    typer.run(main)
