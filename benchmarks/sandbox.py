"""Benchmark the program sandbox: round-trip time of a small program through Sandbox.run.

A typical selection program (a loop over six steps, a branch, three API calls, an f-string)
runs through a warm worker, first the same program every time, as an episode reruns its
last good program (the parent's check and the worker's compiled code are remembered), then
a new program every time (a distinct comment defeats both caches, so the program is parsed,
checked twice and compiled). The worker's start-up is timed too: it is paid on the first
run and after each fault that discards the worker (a timeout, the memory limit, a crash).

Last, the worker's resident memory (``VmRSS`` in ``/proc/PID/status``, so Linux only) after
its first run, in fresh interpreters started for the purpose. A ``spawn`` worker reruns its
parent's main module, so the figure depends on what that module imports; two parents are
measured: one that imports only :mod:`micobot.program` (started with ``python -c``, whose
main module the worker does not rerun) and a script that imports :mod:`micobot.cli` first,
as the ``micobot`` console script does. A bare interpreter is the floor.

    python benchmarks/sandbox.py                # 2000 runs of each, memory over 5 starts
    python benchmarks/sandbox.py --runs 500 --memory-starts 9

Timings are wall-clock per run, median and 99th percentile; run on a quiet machine. The
same program run in process (``Sandbox.run_in_process``, what a trusted program of the
offline meta-planner costs) is timed beside the round trips. Target (issue 19): a worker
starts in under 80 ms.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Annotated

from micobot.program import Call, PlainData, Sandbox

# A spawned worker reruns this script's imports before its own (as it reruns the console
# script's, micobot.__main__, which imports nothing): typer and the byte-code helper are
# imported where the script runs as a script, so the timed start is the worker's alone
# (typer 0.29 takes 40 to 75 ms to import, which the figure counted before).

PROGRAM = """
picked = []
total = 0
for i, step in enumerate(steps):
    total += step["cost"]
    if step["robot"] and step["cost"] <= budget:
        assign(i, "robot")
    else:
        picked.append(i)
if picked:
    ask(picked, f"could you do {len(picked)} of the steps? ({total} s in all)")
"""
INPUTS: dict[str, PlainData] = {
    "steps": [{"name": f"step {i}", "robot": i % 3 != 1, "cost": i + 1} for i in range(6)],
    "budget": 4,
}
API = ("assign", "ask")


def percentiles(seconds: list[float]) -> tuple[float, float]:
    ordered = sorted(seconds)
    p99 = ordered[min(len(ordered) - 1, round(0.99 * (len(ordered) - 1)))]
    return statistics.median(ordered) * 1e3, p99 * 1e3


START_TARGET_MS = 80.0
"""Issue 19: a sandbox worker starts in under 80 ms."""


def time_runs(box: Sandbox, sources: list[str], *, in_process: bool = False) -> list[float]:
    run = box.run_in_process if in_process else box.run
    times = []
    for source in sources:
        started = time.perf_counter()
        calls = run(source, INPUTS, API)
        times.append(time.perf_counter() - started)
        assert calls[0] == Call("assign", (0, "robot")), calls
    return times


# Prints the worker's VmRSS in kB after one run; argv[1] is the program, inputs and API.
MEASURE_WORKER = """
import json, sys
from pathlib import Path
from micobot.program import Sandbox
source, inputs, api = json.loads(sys.argv[1])
with Sandbox() as box:
    box.run(source, inputs, api)
    status = Path(f"/proc/{box.worker_pid}/status").read_text()
print(next(line.split()[1] for line in status.splitlines() if line.startswith("VmRSS:")))
"""
# The console script's own first import (pip writes it for micobot.__main__:main), ahead of
# the measurement: a spawned worker reruns it.
CLI_PARENT = "from micobot.__main__ import main\nif __name__ == '__main__':\n"
BARE = """
from pathlib import Path
status = Path("/proc/self/status").read_text()
print(next(line.split()[1] for line in status.splitlines() if line.startswith("VmRSS:")))
"""


def resident_mb(command: list[str], starts: int) -> float:
    """The median over ``starts`` runs of ``command``, which prints a VmRSS in kB."""
    kilobytes = [
        int(subprocess.run(command, capture_output=True, text=True, check=True).stdout)
        for _ in range(starts)
    ]
    return statistics.median(kilobytes) / 1024


def main(
    runs: Annotated[int, typer.Option(help="Runs per measurement.")] = 2000,
    starts: Annotated[int, typer.Option(help="Worker start-ups to time.")] = 5,
    memory_starts: Annotated[
        int, typer.Option(help="Fresh processes whose worker's memory to measure (0: none).")
    ] = 5,
) -> None:
    print(f"Sandbox.run round trip, {runs} runs each (warm worker)\n")
    print("| program | median ms | p99 ms |")
    print("|---|---:|---:|")
    with Sandbox() as box:
        box.start()
        time_runs(box, [PROGRAM] * 50)  # warm up
        median, p99 = percentiles(time_runs(box, [PROGRAM] * runs))
        print(f"| the same each run (cached check and code) | {median:.3f} | {p99:.3f} |")
        fresh = [f"{PROGRAM}# variant {i}\n" for i in range(runs)]
        median, p99 = percentiles(time_runs(box, fresh))
        print(
            f"| a new one each run (parsed, checked twice, compiled) | {median:.3f} | {p99:.3f} |"
        )
        # What a trusted program costs (micobot.program.trust): the same check, copies and
        # worker function, in this process.
        median, p99 = percentiles(time_runs(box, [PROGRAM] * runs, in_process=True))
        print(f"| the same each run, in process (run_in_process) | {median:.3f} | {p99:.3f} |")
    byte_compiled(Path(__file__).resolve().parents[1] / "src")  # what a worker imports
    start_times = []
    for _ in range(starts):
        box = Sandbox()
        started = time.perf_counter()
        box.start()
        start_times.append(time.perf_counter() - started)
        box.close()
    start_ms = statistics.median(start_times) * 1e3
    verdict = "met" if start_ms < START_TARGET_MS else "NOT met"
    print(
        f"\nworker start-up: median {start_ms:.0f} ms over {starts}; "
        f"target under {START_TARGET_MS:g} ms: {verdict}"
    )
    if memory_starts:
        request = json.dumps([PROGRAM, INPUTS, list(API)])
        print(f"\nResident memory (VmRSS) after one run, median of {memory_starts} starts\n")
        print("| process | MB |")
        print("|---|---:|")
        mb = resident_mb([sys.executable, "-c", MEASURE_WORKER, request], memory_starts)
        print(f"| the worker, parent imports only micobot.program | {mb:.1f} |")
        with tempfile.TemporaryDirectory() as tmp:
            script = Path(tmp) / "cli_parent.py"
            indented = "".join(f"    {line}\n" for line in MEASURE_WORKER.strip().splitlines())
            script.write_text(CLI_PARENT + indented)
            mb = resident_mb([sys.executable, str(script), request], memory_starts)
        print(f"| the worker, under the micobot console script | {mb:.1f} |")
        mb = resident_mb([sys.executable, "-c", BARE], memory_starts)
        print(f"| a bare interpreter (python -c) | {mb:.1f} |")


if __name__ == "__main__":
    import typer
    from bytecode import byte_compiled  # timed as an install runs it: from byte code

    typer.run(main)
