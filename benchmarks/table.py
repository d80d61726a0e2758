"""The whole offline simulation table: its wall time, and the quality bars of issue 7.

Every method but ``llm`` x 8 simulated people (mood positive/negative x p_help 0, 0.3, 0.7,
1.0) x 10 trials x the paper's three tasks, as ``micobot bench`` runs it (the same
``plan_sweep`` and ``run_sweep``, worker processes included), into a fresh folder. Prints
the wall time and episodes per second, then per task each method's average success, human
effort and success per second of human effort, MICoBot's gap to the oracle per setting, and
whether MICoBot's success is above that of random, rl and every ablation at no more human
effort per success.

    python benchmarks/table.py [--workers 2] [--trials 10] [--out DIR]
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
RIVALS = ("random", "rl", "r-init", "h-init", "no-p-help", "no-hierarchy")


def main(
    workers: Annotated[int, typer.Option(help="Worker processes.")] = 2,
    trials: Annotated[int, typer.Option(help="Trials per human setting.")] = 10,
    out: Annotated[Path | None, typer.Option(help="Keep the sweep here (default: temp).")] = None,
) -> None:
    methods = [m for m in METHODS if m not in NEEDS_LLM]
    folder = out or Path(tempfile.mkdtemp(prefix="micobot-table-"))
    jobs = bench.plan_sweep(list(TASKS), methods, trials=trials)
    start = time.perf_counter()
    ran = bench.run_sweep(jobs, folder, workers=workers)
    wall = time.perf_counter() - start
    print(
        f"{ran} episodes ({len(methods)} methods x 8 settings x {trials} trials x "
        f"{len(TASKS)} tasks) in {wall:.1f} s with {workers} workers: "
        f"{ran / wall:.0f} episodes/s"
    )
    summary = bench.summarise(bench.load_records(folder))
    report: dict[str, Any] = {"wall_s": round(wall, 2), "episodes": ran, "tasks": {}}
    for task in TASKS:
        rows = summary[task]
        print(f"\n{task}")
        print("| method | success | human effort (s) | success %/s of effort |")
        print("|---|---:|---:|---:|")
        for method in methods:
            m = rows[method]
            spe = m["success_per_effort"]
            print(
                f"| {method} | {m['success_rate']:.1%} | {m['human_effort_s']:.1f} | "
                f"{'-' if spe is None else f'{spe:.2f}'} |"
            )
        ours = rows["micobot"]
        bars = {}
        for rival in RIVALS:
            them = rows[rival]
            above = ours["success_rate"] > them["success_rate"]
            cheaper = (ours["success_per_effort"] or 0) >= (them["success_per_effort"] or 0)
            bars[rival] = {"success_above": above, "effort_per_success_no_more": cheaper}
            print(
                f"  vs {rival}: success {'above' if above else 'NOT above'}, "
                f"success per effort {'no worse' if cheaper else 'WORSE'}"
            )
        gaps = {
            name: round(rows["oracle"]["settings"][name]["success_rate"] - s["success_rate"], 2)
            for name, s in ours["settings"].items()
        }
        print(f"  gap to oracle per setting: {gaps}")
        report["tasks"][task] = {"bars": bars, "oracle_gap": gaps}
    (folder / "table_report.json").write_text(json.dumps(report, indent=2), encoding="utf-8")
    print(f"\nrecords in {folder}")


if __name__ == "__main__":
    typer.run(main)
