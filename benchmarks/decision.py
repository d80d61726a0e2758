"""Benchmark one MICoBot decision: L1 + L2 + L3 per robot turn, offline engine.

Plays episodes of every built-in task against offline humans over the paper's 8 settings
and times each call of ``MicobotPolicy.act`` (parse, p_H, the meta-planner's allocation
program, Eq. 1, the selection program, the utterance), and separately the time spent
running the programs. The programs run as the robot runs them by default
(:class:`~micobot.program.trust.TrustedRunner`: the offline meta-planner's own in
process); ``--sandbox-all`` sends every one through the sandbox's worker, as before.

    python benchmarks/decision.py [--episodes 80] [--sandbox-all]
    python benchmarks/decision.py --rounds 5 [--against /tmp/old]   # side by side

Each task's p99 is printed beside issue 19's target (under 2 ms on every built-in task),
and the median over all tasks beside issue 15's budget (a median turn under 1 ms). Beside
the wall-clock p99 stands the p99 of the thread's CPU time in a turn: on a shared machine a
turn the host took the core from is slow on the clock, not in CPU.

A p99 of a few hundred turns is their fourth-slowest or so, and moves with the host's
load from one run to the next. ``--rounds`` plays the episodes in that many fresh
processes (each with cold caches, as one run is) and prints each task's median over the
rounds; with ``--against`` an export of other code's ``src`` plays in alternate rounds, so
both meet the same moments of the host, and the ratios of the medians are printed.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import time
from collections.abc import Collection, Mapping
from pathlib import Path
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
        self.turns: list[tuple[float, float, float]] = []  # (total, sandbox, CPU) seconds

    def act(self, observation: Observation) -> RobotAction:
        before = self.timed.seconds
        t0, c0 = time.perf_counter(), time.thread_time()
        action = super().act(observation)
        cpu = time.thread_time() - c0
        self.turns.append((time.perf_counter() - t0, self.timed.seconds - before, cpu))
        return action


def play(episodes: int, sandbox_all: bool) -> dict[str, list[tuple[float, float, float]]]:
    """Each built-in task's turns, after one warm-up episode."""
    settings = [(mood, p) for mood in Mood for p in (0.0, 0.3, 0.7, 1.0)]
    turns: dict[str, list[tuple[float, float, float]]] = {}
    with TrustedRunner(sandbox_all=sandbox_all) as box:
        if sandbox_all:
            box.sandbox.start()
        timed = TimedRunner(box)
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
            turns[name] = policy.turns
        turns["programs"] = [(float(box.in_process), float(box.sandboxed), 0.0)]
    return turns


def figures(turns: list[tuple[float, float, float]]) -> dict[str, float]:
    """Median and p99 of the turns' wall-clock time, p99 of their CPU time, in ms."""
    total = np.array([t for t, _, _ in turns])
    cpu = np.array([c for _, _, c in turns])
    return {
        "turns": len(total),
        "median": float(np.median(total) * 1e3),
        "p99": float(np.percentile(total, 99) * 1e3),
        "cpu_p99": float(np.percentile(cpu, 99) * 1e3),
        "share": float(np.median([s / t for t, s, _ in turns])),
    }


ROOT = Path(__file__).resolve().parent.parent


def _round(src: Path, episodes: int, sandbox_all: bool) -> dict[str, dict[str, float]]:
    """One run in a fresh process, with ``src`` first on the path."""
    command = [sys.executable, __file__, "--episodes", str(episodes), "--json"]
    out = subprocess.run(
        [*command, *(["--sandbox-all"] if sandbox_all else [])],
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONPATH": str(src), "PATH": "/usr/bin:/bin", "PYTHONHASHSEED": "0"},
    )
    return dict(json.loads(out.stdout.strip().splitlines()[-1]))


def side_by_side(episodes: int, sandbox_all: bool, rounds: int, against: Path | None) -> None:
    codes = {"this": ROOT / "src", **({"other": against / "src"} if against else {})}
    runs: dict[str, list[dict[str, dict[str, float]]]] = {code: [] for code in codes}
    for _ in range(rounds):
        for code, src in codes.items():
            runs[code].append(_round(src, episodes, sandbox_all))
    names = [name for name in runs["this"][0] if name != "all"] + ["all"]
    print(f"{episodes} episodes per task, {rounds} rounds in fresh processes; medians of rounds\n")
    head = f"| task | p99 ms | CPU p99 ms | median ms | p99 under {P99_TARGET_MS:g} ms |"
    rule = "|---|---:|---:|---:|---|"
    if against:
        head += " other p99 | other CPU p99 | other median | p99 ratio | CPU p99 ratio |"
        rule += "---:|---:|---:|---:|---:|"
    print(head)
    print(rule)
    for name in names:
        mid = {
            code: {
                k: statistics.median(r[name][k] for r in rs) for k in ("p99", "cpu_p99", "median")
            }
            for code, rs in runs.items()
        }
        this = mid["this"]
        spread = [round(r[name]["p99"], 2) for r in runs["this"]]
        verdict = "met" if this["p99"] < P99_TARGET_MS else "not met"
        row = (
            f"| {name} | {this['p99']:.2f} {spread} | {this['cpu_p99']:.2f} | "
            f"{this['median']:.2f} | {verdict} |"
        )
        if against:
            other = mid["other"]
            row += (
                f" {other['p99']:.2f} | {other['cpu_p99']:.2f} | {other['median']:.2f} | "
                f"{this['p99'] / other['p99']:.2f} | {this['cpu_p99'] / other['cpu_p99']:.2f} |"
            )
        print(row)


def main(
    episodes: Annotated[int, typer.Option(help="Episodes per task.")] = 80,
    sandbox_all: Annotated[
        bool, typer.Option(help="Every program through the sandbox's worker (as before).")
    ] = False,
    rounds: Annotated[
        int, typer.Option(min=1, help="Runs in fresh processes; their medians are printed.")
    ] = 1,
    against: Annotated[
        Path | None, typer.Option(help="An export of other code, run in alternate rounds.")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Figures as JSON, for a round.")] = False,
) -> None:
    if rounds > 1 or against is not None:
        side_by_side(episodes, sandbox_all, rounds, against)
        return
    turns = play(episodes, sandbox_all)
    in_process, sandboxed, _ = turns.pop("programs")[0]
    everything = [turn for task_turns in turns.values() for turn in task_turns]
    if as_json:
        found = {name: figures(t) for name, t in turns.items()}
        print(json.dumps({**found, "all": figures(everything)}))
        return
    where = "every program in a warm sandbox worker" if sandbox_all else "the default runner"
    print(f"{episodes} episodes per task, 8 human settings, {where}\n")
    print(
        f"| task | turns | median ms | p99 ms | CPU p99 ms | p99 under {P99_TARGET_MS:g} ms "
        "| programs' share of the median turn |"
    )
    print("|---|---:|---:|---:|---:|---|---:|")
    for name, task_turns in turns.items():
        f = figures(task_turns)
        verdict = "met" if f["p99"] < P99_TARGET_MS else "not met"
        print(
            f"| {name} | {f['turns']:.0f} | {f['median']:.2f} | {f['p99']:.2f} | "
            f"{f['cpu_p99']:.2f} | {verdict} | {f['share']:.0%} |"
        )
    f = figures(everything)
    print(f"\nall tasks: median {f['median']:.2f} ms, p99 {f['p99']:.2f} ms")
    verdict = "met" if f["median"] < MEDIAN_TARGET_MS else "NOT met"
    print(f"issue 15's budget, a median turn under {MEDIAN_TARGET_MS:g} ms: {verdict}")
    print(f"programs run in process: {in_process:.0f}, in the worker: {sandboxed:.0f}")


if __name__ == "__main__":
    typer.run(main)
