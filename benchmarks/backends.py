"""Local processes against Ray: the same sweep end to end, at several sizes.

Each run is the command a researcher types, ``micobot bench --workers K --backend B``
over the paper's three tasks and every method but ``llm`` and ``b1`` (the default table)
with ``--trials N``, into a fresh folder, in a fresh interpreter: Ray's start and shutdown
are in the figure, as they are in the researcher's wait. Runs alternate between the
back-ends, size by size. Ray runs a local cluster of K CPUs (``ray.init(num_cpus=K)``);
since issue 19 each of its tasks plays a batch of episodes (``bench.sweep.ray_batches``).

    python benchmarks/backends.py [--trials 1,3,10] [--workers 2] [--repeats 3]
    python benchmarks/backends.py --against /path/to/old/src   # Ray before batching too

Prints the median wall time of each back-end per size and where Ray overtakes local
processes (if it does at any size measured); with ``--against SRC``, also Ray under that
checkout's code (one episode per Ray task before issue 19), in the same alternation.
"""

from __future__ import annotations

import statistics
from pathlib import Path
from typing import Annotated

import typer
from table import time_command  # the same timing of a whole command, under any src

HERE = Path(__file__).resolve().parents[1] / "src"


def one_run(trials: int, workers: int, backend: str, src: Path = HERE) -> float:
    """Seconds for one ``micobot bench`` of ``trials`` trials on ``backend`` under ``src``."""
    args = ["bench", "--trials", str(trials), "--workers", str(workers), "--backend", backend]
    return time_command([*args, "--json"], src)


def main(
    trials: Annotated[str, typer.Option(help="Comma-separated trials per setting.")] = "1,3,10",
    workers: Annotated[int, typer.Option(help="Local processes, and Ray's CPUs.")] = 2,
    repeats: Annotated[int, typer.Option(help="Runs of each back-end per size.")] = 3,
    against: Annotated[
        Path | None, typer.Option(help="Another checkout's src: its Ray runs alongside.")
    ] = None,
) -> None:
    sizes = [int(t) for t in trials.split(",") if t.strip()]
    episodes_per_trial = 12 * 8 * 3  # methods x settings x tasks of the default table
    print(f"`micobot bench --workers {workers}`, local processes against Ray, {repeats} runs\n")
    before = " Ray before batching: median s |" if against else ""
    print(f"| trials | episodes | local: median s | Ray: median s | Ray / local |{before}")
    print("|---:|---:|---:|---:|---:|" + ("---:|" if against else ""))
    overtakes = None
    runs = {"local": ("local", HERE), "ray": ("ray", HERE)}
    if against:
        runs["ray before"] = ("ray", against.resolve())
    for n in sizes:
        times: dict[str, list[float]] = {name: [] for name in runs}
        for _ in range(repeats):
            for name, (backend, src) in runs.items():
                times[name].append(one_run(n, workers, backend, src))
        local, ray = statistics.median(times["local"]), statistics.median(times["ray"])
        old = f" {statistics.median(times['ray before']):.1f} |" if against else ""
        print(
            f"| {n} | {n * episodes_per_trial} | {local:.1f} | {ray:.1f} | {ray / local:.2f} |"
            f"{old}",
            flush=True,
        )
        if ray < local and overtakes is None:
            overtakes = n
    if overtakes is None:
        print(f"\nRay does not overtake {workers} local processes at any size measured.")
    else:
        print(f"\nRay overtakes {workers} local processes from {overtakes} trials per setting.")


if __name__ == "__main__":
    typer.run(main)
