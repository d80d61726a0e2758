"""The whole offline simulation table: its wall time per family, and each comparison's test.

Every method but ``llm`` and ``b1`` x 8 simulated settings (mood positive/negative x p_help
0, 0.3, 0.7, 1.0) x trials x the paper's three tasks, for each family of simulated people,
as ``micobot bench`` runs it (the same ``plan_sweep`` and ``run_sweep``, worker processes
included), into a fresh folder. Prints the wall time and episodes per second of each
family's table (families run one after the other, so their times compare side by side in
one run), then per family and task each method's success with its Wilson interval and
its verdict against MICoBot (Fisher's exact test: leads, ties or trails).

    python benchmarks/table.py [--people calibrated,legacy] [--seeds test] [--trials 10]
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from micobot import bench
from micobot.methods import METHODS, NEEDS_LLM

TASKS = ("pour_package", "assemble_car", "pack_gift_box")


def main(
    people: Annotated[str, typer.Option(help="Comma-separated families.")] = "calibrated,legacy",
    seeds: Annotated[str, typer.Option(help="dev or test.")] = "test",
    workers: Annotated[int, typer.Option(help="Worker processes.")] = 2,
    trials: Annotated[int, typer.Option(help="Trials per human setting.")] = 10,
    out: Annotated[Path | None, typer.Option(help="Keep the sweep here (default: temp).")] = None,
) -> None:
    methods = [m for m in METHODS if m not in NEEDS_LLM]
    folder = out or Path(tempfile.mkdtemp(prefix="micobot-table-"))
    report: dict[str, Any] = {"seeds": seeds, "trials": trials, "families": {}}
    families = [f.strip() for f in people.split(",") if f.strip()]
    for family in families:
        jobs = bench.plan_sweep(list(TASKS), methods, trials=trials, people=[family], seeds=seeds)
        start = time.perf_counter()
        ran = bench.run_sweep(jobs, folder, workers=workers)
        wall = time.perf_counter() - start
        print(
            f"{family}: {ran} episodes ({len(methods)} methods x 8 settings x {trials} trials x "
            f"{len(TASKS)} tasks) in {wall:.1f} s with {workers} workers: "
            f"{ran / wall if wall else 0:.0f} episodes/s"
        )
        report["families"][family] = {"wall_s": round(wall, 2), "episodes": ran, "tasks": {}}
    summaries = bench.summarise_families(bench.load_records(folder))
    for family in families:
        for task in TASKS:
            rows = summaries[family][task]
            print(f"\n{family}, {task}")
            print("| method | success | 95% interval | vs micobot (Fisher p) |")
            print("|---|---:|---:|---|")
            verdicts = {}
            for method in methods:
                m = rows[method]
                low, high = m["success_ci"]
                versus = m.get("vs_micobot")
                verdict = (
                    "—" if versus is None else f"{versus['verdict']} ({versus['fisher_p']:.3f})"
                )
                verdicts[method] = None if versus is None else versus["verdict"]
                print(f"| {method} | {m['success_rate']:.1%} | {low:.0%}–{high:.0%} | {verdict} |")
            report["families"][family]["tasks"][task] = verdicts
    (folder / "table_report.json").write_text(json.dumps(report, indent=2), encoding="utf-8")
    print(f"\nrecords in {folder}")


if __name__ == "__main__":
    typer.run(main)
