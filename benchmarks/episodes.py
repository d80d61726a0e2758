"""Benchmark simulated episodes per second, offline engine, rendering off.

The paper's simulation table is 8 methods x 8 human settings (mood positive/negative x
p_help 0, 0.3, 0.7, 1.0) x 10 trials = 640 episodes on Task 1. This script runs that many
episodes of the policy available now (AskForHelpPolicy) over the same 8 settings, in one
process and in 2 worker processes, and prints episodes per second per task.

    python benchmarks/episodes.py
    python benchmarks/episodes.py --episodes 640 --tasks pour_package
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from typing import Annotated

import typer

from micobot.robot import AskForHelpPolicy
from micobot.sim import Collaboration, HumanProfile, Mood, OfflineHuman, layout_task, run_episode
from micobot.taskfile import builtin_tasks, load_task

SETTINGS = [(mood, p) for mood in Mood for p in (0.0, 0.3, 0.7, 1.0)]


def run_chunk(task_name: str, first: int, count: int) -> tuple[int, int]:
    """Run episodes ``first .. first + count - 1`` (cycling the 8 settings); return
    (episodes, successes)."""
    task = load_task(task_name)
    layout = layout_task(task)
    sims = {
        (mood, p): (
            Collaboration(
                task, layout, OfflineHuman(HumanProfile(p_help=p, mood=mood, initiative=0.1))
            ),
            AskForHelpPolicy(task),
        )
        for mood, p in SETTINGS
    }
    successes = 0
    for i in range(first, first + count):
        sim, policy = sims[SETTINGS[i % len(SETTINGS)]]
        successes += bool(run_episode(sim, policy, seed=i).summary["success"])
    return count, successes


def main(
    episodes: Annotated[int, typer.Option(help="Episodes per task and configuration.")] = 640,
    tasks: Annotated[list[str] | None, typer.Option(help="Tasks (default: all built-in).")] = None,
    workers: Annotated[int, typer.Option(help="Worker processes for the parallel run.")] = 2,
) -> None:
    print(f"{episodes} episodes per task over the 8 human settings, offline engine, no rendering\n")
    print(f"| task | 1 process: s | episodes/s | {workers} workers: s | episodes/s | speed-up |")
    print("|---|---:|---:|---:|---:|---:|")
    with ProcessPoolExecutor(workers) as pool:
        list(
            pool.map(run_chunk, ["pour_package"] * workers, [0] * workers, [1] * workers)
        )  # warm up
        for name in tasks or builtin_tasks():
            t0 = time.perf_counter()
            run_chunk(name, 0, episodes)
            serial = time.perf_counter() - t0
            share = [episodes // workers + (i < episodes % workers) for i in range(workers)]
            starts = [sum(share[:i]) for i in range(workers)]
            t0 = time.perf_counter()
            list(pool.map(run_chunk, [name] * workers, starts, share))
            parallel = time.perf_counter() - t0
            print(
                f"| {name} | {serial:.2f} | {episodes / serial:.0f} | {parallel:.2f} | "
                f"{episodes / parallel:.0f} | {serial / parallel:.2f}× |"
            )


if __name__ == "__main__":
    typer.run(main)
