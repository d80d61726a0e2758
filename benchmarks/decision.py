"""Benchmark one MICoBot decision: L1 + L2 + L3 per robot turn, offline engine.

Plays episodes of every built-in task against offline humans over the paper's 8 settings
and times each call of ``MicobotPolicy.act`` (parse, p_H, the meta-planner's allocation
program, Eq. 1, the selection program, the utterance), and separately the time spent
running the programs. The programs run as the robot runs them by default
(:class:`~micobot.program.trust.TrustedRunner`: the offline meta-planner's own in
process); ``--sandbox-all`` sends every one through the sandbox's worker, as before.

    python benchmarks/decision.py [--episodes 80] [--sandbox-all]

Each task's p99 is printed beside issue 19's target (under 2 ms on every built-in task),
and the median over all tasks beside issue 15's budget (a median turn under 1 ms).
"""

from __future__ import annotations

import time
from collections.abc import Collection, Mapping
from typing import Annotated, Any

import numpy as np
import typer

from micobot.interaction import Observation, RobotAction
from micobot.program.metaplanner import ProgramRunner
from micobot.program.sandbox import Call
from micobot.program.trust import TrustedRunner
from micobot.robot import MicobotPolicy
from micobot.sim import Collaboration, HumanProfile, Mood, OfflineHuman, layout_task, run_episode
from micobot.taskfile import builtin_tasks, load_task

P99_TARGET_MS = 2.0
"""Issue 19: one decision's p99 on every built-in task, serve_dinner included."""
MEDIAN_TARGET_MS = 1.0
"""Issue 15: the median turn, offline."""


class TimedRunner:
    """A program runner, with the seconds of each run recorded."""

    def __init__(self, box: ProgramRunner) -> None:
        self.box, self.seconds = box, 0.0

    def run(self, source: str, inputs: Mapping[str, Any], api: Collection[str]) -> list[Call]:
        t0 = time.perf_counter()
        try:
            return self.box.run(source, inputs, api)
        finally:
            self.seconds += time.perf_counter() - t0


class TimedPolicy(MicobotPolicy):
    def __init__(self, *args: Any, timed: TimedRunner, **kwargs: Any) -> None:
        super().__init__(*args, runner=timed, **kwargs)
        self.timed = timed
        self.turns: list[tuple[float, float]] = []  # (total, sandbox) seconds

    def act(self, observation: Observation) -> RobotAction:
        before = self.timed.seconds
        t0 = time.perf_counter()
        action = super().act(observation)
        self.turns.append((time.perf_counter() - t0, self.timed.seconds - before))
        return action


def main(
    episodes: Annotated[int, typer.Option(help="Episodes per task.")] = 80,
    sandbox_all: Annotated[
        bool, typer.Option(help="Every program through the sandbox's worker (as before).")
    ] = False,
) -> None:
    settings = [(mood, p) for mood in Mood for p in (0.0, 0.3, 0.7, 1.0)]
    where = "every program in a warm sandbox worker" if sandbox_all else "the default runner"
    print(f"{episodes} episodes per task, 8 human settings, {where}\n")
    print(
        f"| task | turns | median ms | p99 ms | p99 under {P99_TARGET_MS:g} ms "
        "| programs' share of the median turn |"
    )
    print("|---|---:|---:|---:|---|---:|")
    with TrustedRunner(sandbox_all=sandbox_all) as box:
        if sandbox_all:
            box.sandbox.start()
        timed = TimedRunner(box)
        everything: list[tuple[float, float]] = []
        for name in builtin_tasks():
            task = load_task(name)
            layout = layout_task(task)
            policy = TimedPolicy(task, timed=timed)
            run_episode(
                Collaboration(task, layout, OfflineHuman(HumanProfile())), policy, 10_000
            )  # warm up
            policy.turns.clear()
            for i in range(episodes):
                mood, p = settings[i % len(settings)]
                human = OfflineHuman(HumanProfile(p_help=p, mood=mood, initiative=0.1))
                run_episode(Collaboration(task, layout, human), policy, i)
            total = np.array([t for t, _ in policy.turns])
            share = np.array([s / t for t, s in policy.turns])
            everything += policy.turns
            p99 = np.percentile(total, 99) * 1e3
            verdict = "met" if p99 < P99_TARGET_MS else "not met"
            print(
                f"| {name} | {len(total)} | {np.median(total) * 1e3:.2f} | "
                f"{p99:.2f} | {verdict} | {np.median(share):.0%} |"
            )
        total = np.array([t for t, _ in everything])
        median, p99 = np.median(total) * 1e3, np.percentile(total, 99) * 1e3
        print(f"\nall tasks: median {median:.2f} ms, p99 {p99:.2f} ms")
        verdict = "met" if median < MEDIAN_TARGET_MS else "NOT met"
        print(f"issue 15's budget, a median turn under {MEDIAN_TARGET_MS:g} ms: {verdict}")
        print(f"programs run in process: {box.in_process}, in the worker: {box.sandboxed}")


if __name__ == "__main__":
    typer.run(main)
