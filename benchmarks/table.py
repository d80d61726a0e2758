"""The whole offline simulation table: its wall time per family, and each comparison's test.

Every method but ``llm`` and ``b1`` x 8 simulated settings (mood positive/negative x p_help
0, 0.3, 0.7, 1.0) x trials x the paper's three tasks, for each family of simulated people,
as ``micobot bench`` runs it (the same ``plan_sweep`` and ``run_sweep``, worker processes
included), into a fresh folder. Prints the wall time and episodes per second of each
family's table (families run one after the other, so their times compare side by side in
one run), then per family and task each method's success with its Wilson interval and
its verdict against MICoBot (Fisher's exact test: leads, ties or trails).

    python benchmarks/table.py [--people calibrated,legacy] [--seeds test] [--trials 10]
    python benchmarks/table.py --people all --against /path/to/old/src --runs 3

``--people all`` is every family of the zoo. ``--against SRC`` first times the command
itself, ``micobot bench --workers K --people F,...`` (every family given, in one command),
under this checkout's code and under ``SRC`` (another checkout's ``src``), alternating,
``--runs`` times each in fresh interpreters, and prints the medians and their ratio.

Targets (issue 19), printed beside each figure: the whole offline table (one family) in at
most a third of the time the code before issue 19 takes side by side, and under 10 s on a
quiet machine; every family's table under 45 s in all.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any

import typer
from bytecode import byte_compiled  # timed as an install runs it: from byte code

from micobot import bench
from micobot.methods import METHODS, NEEDS_LLM
from micobot.people.zoo import FAMILIES

TASKS = ("pour_package", "assemble_car", "pack_gift_box")


HERE = Path(__file__).resolve().parents[1] / "src"
"""This checkout's code."""


def time_command(args: Sequence[str], src: Path) -> float:
    """Seconds for ``python -m micobot ARGS --out FRESH`` with ``src`` first on the path."""
    env = {**os.environ, "PYTHONPATH": str(byte_compiled(src))}
    with tempfile.TemporaryDirectory(prefix="micobot-bench-") as folder:
        command = [sys.executable, "-m", "micobot", *args, "--out", str(Path(folder) / "out")]
        started = time.perf_counter()
        done = subprocess.run(command, capture_output=True, text=True, env=env)
        wall = time.perf_counter() - started
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} under {src} failed:\n{done.stderr[-2000:]}")
    return wall


def interleaved(
    args: Sequence[str], versions: Mapping[str, Path], runs: int
) -> dict[str, list[float]]:
    """Each version's wall times of ``args``, the versions alternating run by run."""
    times: dict[str, list[float]] = {name: [] for name in versions}
    for _ in range(runs):
        for name, src in versions.items():
            times[name].append(time_command(args, src))
    return times


def describe(times: Sequence[float]) -> str:
    return f"{statistics.median(times):.2f} s ({', '.join(f'{t:.1f}' for t in times)})"


def met_or_not(met: bool) -> str:
    return "met" if met else "NOT met"


ONE_TABLE_S = 10.0  # one family's table, on a quiet machine
EVERY_FAMILY_S = 45.0  # every family's tables, one after the other
RATIO = 1 / 3  # against the code before issue 19, side by side


def compare(
    families: list[str], seeds: str, workers: int, trials: int, against: Path, runs: int
) -> None:
    """Time ``micobot bench`` per family and for all families, this code against ``against``."""
    versions = {"this": HERE, "before": against.resolve()}
    base = ["bench", "--workers", str(workers), "--seeds", seeds, "--trials", str(trials)]
    rows = [families]  # one family: the whole offline table; several: all of them in one go
    print(f"`micobot bench --workers {workers}`, {runs} runs each, alternating (this: {HERE})\n")
    print("| families | this: median (runs) | before: median (runs) | this / before | target |")
    print("|---|---:|---:|---:|---|")
    for row in rows:
        times = interleaved([*base, "--people", ",".join(row)], versions, runs)
        this, before = (statistics.median(times[v]) for v in versions)
        if len(row) == 1:
            target = (
                f"≤ {RATIO:.2f}: {met_or_not(this / before <= RATIO)}; "
                f"< {ONE_TABLE_S:g} s: {met_or_not(this < ONE_TABLE_S)}"
            )
        else:
            target = f"< {EVERY_FAMILY_S:g} s: {met_or_not(this < EVERY_FAMILY_S)}"
        print(
            f"| {','.join(row)} | {describe(times['this'])} | {describe(times['before'])} | "
            f"{this / before:.2f} | {target} |",
            flush=True,
        )
    print()


def main(
    people: Annotated[str, typer.Option(help="Comma-separated families.")] = "calibrated,legacy",
    seeds: Annotated[str, typer.Option(help="dev or test.")] = "test",
    workers: Annotated[int, typer.Option(help="Worker processes.")] = 2,
    trials: Annotated[int, typer.Option(help="Trials per human setting.")] = 10,
    out: Annotated[Path | None, typer.Option(help="Keep the sweep here (default: temp).")] = None,
    against: Annotated[
        Path | None, typer.Option(help="Another checkout's src: time the command against it.")
    ] = None,
    runs: Annotated[int, typer.Option(help="Runs of each version with --against.")] = 3,
) -> None:
    methods = [m for m in METHODS if m not in NEEDS_LLM]
    folder = out or Path(tempfile.mkdtemp(prefix="micobot-table-"))
    report: dict[str, Any] = {"seeds": seeds, "trials": trials, "families": {}}
    families = list(FAMILIES) if people == "all" else [f.strip() for f in people.split(",")]
    families = [f for f in families if f]
    if against is not None:
        compare(families, seeds, workers, trials, against, runs)
    walls = []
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
        quiet = met_or_not(wall < ONE_TABLE_S)
        print(f"  target: under {ONE_TABLE_S:g} s on a quiet machine: {quiet}")
        walls.append(wall)
        report["families"][family] = {"wall_s": round(wall, 2), "episodes": ran, "tasks": {}}
    if set(families) >= set(FAMILIES):
        total = sum(walls)
        print(
            f"every family: {total:.1f} s in all; target under {EVERY_FAMILY_S:g} s: "
            f"{met_or_not(total < EVERY_FAMILY_S)}"
        )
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
