"""How often the robot retries a step blindly: MICoBot with experience against the fixed Q_R.

For each method and task it plays the bench's episodes (calibrated person, 8 settings,
``--trials`` each, dev or test seeds) and counts the robot's failed attempts, the episodes
in which it failed the same step three or more times running, its success and the person's
share of steps (docs/robot-q.md).

    python benchmarks/retries.py
    python benchmarks/retries.py --trials 10 --seeds test
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from typing import Annotated

import typer

from micobot.bench.report import PAPER_TASKS
from micobot.bench.sweep import Job, plan_sweep, play
from micobot.interaction import EventKind


def count(job: Job) -> tuple[int, int, bool, float]:
    """(failed attempts, most failures of one step running, success, human share)."""
    result, _ = play(job)
    fails = run = most = 0
    last: int | None = None
    for e in result.events:
        if e.kind is EventKind.FAIL:
            fails += 1
            run = run + 1 if e.step == last else 1
            last, most = e.step, max(most, run)
        elif e.kind is EventKind.DO:
            run, last = 0, None
    summary = result.summary
    return fails, most, bool(summary["success"]), float(summary["human_share"])


def main(
    trials: Annotated[int, typer.Option(min=1)] = 5,
    seeds: Annotated[str, typer.Option(help="dev or test")] = "dev",
    workers: Annotated[int, typer.Option(min=1)] = 2,
) -> None:
    print(
        "| task | method | episodes | failed attempts | episodes with 3+ running | success "
        "| human share |"
    )
    print("|---|---|---:|---:|---:|---:|---:|")
    with ProcessPoolExecutor(workers) as pool:
        for task in PAPER_TASKS:
            for method in ("micobot", "fixed-qr"):
                jobs = plan_sweep([task], [method], trials=trials, seeds=seeds)
                rows = list(pool.map(count, jobs, chunksize=8))
                n = len(rows)
                print(
                    f"| {task} | {method} | {n} | {sum(r[0] for r in rows)} | "
                    f"{sum(r[1] >= 3 for r in rows)} | {sum(r[2] for r in rows) / n:.0%} | "
                    f"{sum(r[3] for r in rows) / n:.0%} |"
                )


if __name__ == "__main__":
    typer.run(main)
