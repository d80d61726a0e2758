"""Check every line the robot says in a whole offline sweep against the grammar check.

The sweep is ``micobot bench``'s default table (the paper's three tasks, every method but
``llm`` and ``b1``, 8 person settings, 10 trials: 2,640 episodes at 11 methods) against the
calibrated person, on test seeds. Every robot line is run through
:func:`micobot.dialog.grammar.problems` (subject-verb agreement with the task's names,
articles, bare verbs after prepositions); the script prints how many lines it read, how many
failed and the first failures, and the episodes' name switches (a thing called two names
by the robot in one episode).

    python benchmarks/grammar_sweep.py
    python benchmarks/grammar_sweep.py --trials 2 --seeds dev
"""

from __future__ import annotations

import collections
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Annotated

import typer

from micobot.bench.report import PAPER_TASKS
from micobot.bench.sweep import Job, plan_sweep, play
from micobot.dialog import grammar
from micobot.methods import METHODS, NEEDS_LLM
from micobot.taskfile import load_task


def check(job: Job) -> tuple[int, list[str], int]:
    """(robot lines, problems found, name switches) of one episode."""
    result, _ = play(job)
    task = load_task(job.task)
    lines = [d["text"] for d in result.dialog() if d["speaker"] == "robot"]
    found = [
        f"{job.task}/{job.method}: {line!r}: {p}"
        for line in lines
        for p in grammar.problems(line, task)
    ]
    return len(lines), found, int(result.summary["name_switches"])


def main(
    trials: Annotated[int, typer.Option(min=1)] = 10,
    seeds: Annotated[str, typer.Option(help="dev or test")] = "test",
    workers: Annotated[int, typer.Option(min=1)] = 2,
) -> None:
    methods = [m for m in METHODS if m not in NEEDS_LLM]
    jobs = plan_sweep(PAPER_TASKS, methods, trials=trials, seeds=seeds)
    # RECB needs MICoBot's measured share; its words are MICoBot's own templates either way
    started = time.perf_counter()
    lines = switches = 0
    problems: list[str] = []
    per_method: collections.Counter[str] = collections.Counter()
    with ProcessPoolExecutor(workers) as pool:
        for job, (n, found, switched) in zip(
            jobs, pool.map(check, jobs, chunksize=16), strict=True
        ):
            lines += n
            switches += switched
            problems += found
            per_method[job.method] += switched
    seconds = time.perf_counter() - started
    print(f"{len(jobs)} episodes, {lines} robot lines in {seconds:.1f} s")
    print(f"lines with a grammar problem: {len(problems)} (target 0)")
    print(f"name switches: {switches} in all (target 0); by method: {dict(per_method)}")
    for p in problems[:20]:
        print("  ", p)
    raise typer.Exit(1 if problems or switches else 0)


if __name__ == "__main__":
    typer.run(main)
