"""Benchmark the study's offline path: init, simulate N participants, analyze (the issue's
"under a minute" for 18), as a user runs them, and in-process per participant.

    python benchmarks/study.py                      # 18 participants, 3 repeats
    python benchmarks/study.py --participants 6 --repeats 5

Each repeat runs ``micobot study init D && micobot study simulate --design D/offline.yaml
--participants N --db D/s.db && micobot study analyze D/s.db --json`` in fresh
subprocesses (so interpreter start-up counts, as it does for a user) and prints the median
wall time, then the median seconds per simulated participant in this process.
Timings are medians; run on a quiet machine.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Annotated

import typer


def _micobot(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "micobot", *args], check=True, capture_output=True)


def main(
    participants: Annotated[int, typer.Option(min=1)] = 18,
    repeats: Annotated[int, typer.Option(min=1)] = 3,
) -> None:
    from micobot.study import load_design, write_designs
    from micobot.study.service import Study
    from micobot.study.simulate import simulate
    from micobot.study.store import Store

    walls, per_participant = [], []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as folder:
            d = Path(folder) / "D"
            started = time.perf_counter()
            _micobot("study", "init", str(d))
            _micobot(
                "study", "simulate", "--design", str(d / "offline.yaml"),
                "--participants", str(participants), "--db", str(d / "s.db"),
            )  # fmt: skip
            _micobot("study", "analyze", str(d / "s.db"), "--json")
            walls.append(time.perf_counter() - started)
            write_designs(str(d / "again"))
            store = Store(d / "again.db")
            study = Study(load_design(d / "again" / "offline.yaml"), store)
            done = simulate(study, participants)
            store.close()
            per_participant.append(done.seconds / participants)
    wall = statistics.median(walls)
    print(
        f"init + simulate {participants} + analyze --json: median {wall:.1f} s wall "
        f"({wall / 60:.2f} of the minute), runs {', '.join(f'{w:.1f}' for w in walls)}"
    )
    print(f"simulate in process: median {statistics.median(per_participant):.3f} s a participant")


if __name__ == "__main__":
    typer.run(main)
