"""Redraw the results' success-against-effort plots from a sweep's recorded tables.

    PYTHONPATH=src python scripts/replot_results.py docs/results/tables.md

`micobot bench` draws these plots when it runs; this script draws them again, with the
current `micobot.bench.report.plot_success_vs_effort` (Wilson error bars, the paper's task
order, labels off the points), from the numbers its `tables.md` recorded: each method's
success rate and 95% Wilson interval (the comparison table, whole percents) and its mean
human effort (the "all" column). Rerunning the sweep gives the same figure from unrounded
numbers. One PNG per family of people, `success_vs_effort-FAMILY.png` beside the tables.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Any

from micobot.bench.report import plot_success_vs_effort

FAMILY = re.compile(r"^# people: (\S+)")
TASK = re.compile(r"^## (\S+)")
EFFORT = re.compile(r"^\| (\S+) \| human effort \(s\) \|.*\| ([0-9.]+) \|$")
SUCCESS = re.compile(r"^\| (\S+) \| (\d+)% \| (\d+)%–(\d+)% \|")


def read_tables(text: str) -> dict[str, dict[str, dict[str, dict[str, Any]]]]:
    """family -> task -> method -> success_rate, success_ci, human_effort_s."""
    out: dict[str, dict[str, dict[str, dict[str, Any]]]] = {}
    family = task = None
    for line in text.splitlines():
        if found := FAMILY.match(line):
            family = found.group(1)
            out[family] = {}
        elif (found := TASK.match(line)) and family is not None:
            task = found.group(1)
            out[family][task] = {}
        elif family is None or task is None:
            continue
        elif found := EFFORT.match(line):
            out[family][task].setdefault(found.group(1), {})["human_effort_s"] = float(
                found.group(2)
            )
        elif found := SUCCESS.match(line):
            method = out[family][task].setdefault(found.group(1), {})
            method["success_rate"] = int(found.group(2)) / 100
            method["success_ci"] = [int(found.group(3)) / 100, int(found.group(4)) / 100]
    return out


def main(tables: str) -> None:
    path = Path(tables)
    for family, summary in read_tables(path.read_text(encoding="utf-8")).items():
        complete = {
            task: {m: v for m, v in methods.items() if {"success_rate", "human_effort_s"} <= set(v)}
            for task, methods in summary.items()
        }
        target = path.with_name(f"success_vs_effort-{family}.png")
        if target.exists() or family == "calibrated":
            plot_success_vs_effort(complete, target)
            print(target)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/results/tables.md")
