"""Start-up: how long `micobot run --json` takes before its first turn, and in all.

Each run starts a fresh interpreter on ``micobot run --json`` (the default task and
method, MICoBot with the offline engine) and notes the wall-clock time from just before
the process is started to the moment the episode begins (``Collaboration.reset``: the
command line parsed, the task loaded, the robot and the person built), then to the end of
the process. Runs are interleaved with the same command under other code when
``--other-src`` names another checkout's ``src`` (for before/after figures).

    python benchmarks/startup.py [--runs 7] [--other-src /path/to/old/src]

Target (issue 19): under 0.5 s before the first turn. The sandbox worker's start is
``benchmarks/sandbox.py``'s last figure (target: under 80 ms).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Annotated

import typer
from bytecode import byte_compiled  # timed as an install runs it: from byte code

TARGET_S = 0.5
COMMAND = ("run", "--json")

# The child: note when the first episode begins, then run the console script's main.
CHILD = """
import sys, time
import micobot.sim.collaboration as collaboration
reset = collaboration.Collaboration.reset
def noted(self, seed):
    if not getattr(noted, "seen", False):
        noted.seen = True
        sys.stderr.write(f"@@first-turn {time.time()!r}\\n")
    return reset(self, seed)
collaboration.Collaboration.reset = noted
from micobot.__main__ import main
sys.argv = ["micobot", *sys.argv[1:]]
main()
"""


def one_run(src: Path) -> tuple[float, float]:
    """(seconds to the first turn, seconds in all) of one fresh ``micobot run --json``."""
    env = {**os.environ, "PYTHONPATH": str(byte_compiled(src))}
    started = time.time()
    done = subprocess.run(
        [sys.executable, "-c", CHILD, *COMMAND], env=env, capture_output=True, text=True
    )
    ended = time.time()
    if done.returncode != 0:
        raise SystemExit(f"micobot run failed under {src}:\n{done.stderr[-2000:]}")
    mark = next(line for line in done.stderr.splitlines() if line.startswith("@@first-turn "))
    return float(mark.split()[1]) - started, ended - started


def main(
    runs: Annotated[int, typer.Option(help="Fresh interpreters per code version.")] = 7,
    other_src: Annotated[
        Path | None, typer.Option(help="Another checkout's src, run interleaved.")
    ] = None,
) -> None:
    here = Path(__file__).resolve().parents[1] / "src"
    versions = {"this": here} | ({"other": other_src.resolve()} if other_src else {})
    first: dict[str, list[float]] = {name: [] for name in versions}
    total: dict[str, list[float]] = {name: [] for name in versions}
    one_run(here)  # warm the file cache
    for _ in range(runs):
        for name, src in versions.items():
            to_turn, in_all = one_run(src)
            first[name].append(to_turn)
            total[name].append(in_all)
    print(f"`micobot run --json`, {runs} fresh interpreters each, interleaved\n")
    print("| code | src | before the first turn: median (min–max) | whole command: median |")
    print("|---|---|---:|---:|")
    for name, src in versions.items():
        f = first[name]
        print(
            f"| {name} | {src} | {statistics.median(f):.3f} s ({min(f):.3f}–{max(f):.3f}) | "
            f"{statistics.median(total[name]):.3f} s |"
        )
    if other_src:
        ratio = statistics.median(first["this"]) / statistics.median(first["other"])
        print(f"\nbefore the first turn, this / other: {ratio:.2f}")
    met = statistics.median(first["this"]) < TARGET_S
    print(
        f"\ntarget: under {TARGET_S} s before the first turn: "
        f"{statistics.median(first['this']):.3f} s, {'met' if met else 'NOT met'}"
    )


if __name__ == "__main__":
    typer.run(main)
