"""What one utterance costs the offline understanding, on lines it has not seen.

    python benchmarks/parse.py                       # this checkout
    python benchmarks/parse.py --against /tmp/old    # and an export of other code, interleaved

Every labelled corpus line (``tests/dialog/corpus*.yaml``) is parsed once per round by a
parser made for the round, so no line is in its caches; a round's figure is the mean time
per line, and the medians of the rounds are printed side by side with their ratio. Each
code runs in its own process (``python -c``) with its own ``src`` first on the path.

    python benchmarks/parse.py --instructions --against /tmp/old   # valgrind's count

``--instructions`` counts the machine instructions a line costs instead of timing it
(valgrind's cachegrind, every ``--every``-th line, the count of a run that only loads and
warms up taken away): the same figure on a busy machine as on a quiet one, which a shared
two-core machine's timings are not. It needs ``valgrind`` (Debian's package).
"""

from __future__ import annotations

import json
import re
import shutil
import statistics
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any

import typer

ROOT = Path(__file__).resolve().parent.parent

_ROUND = r"""
import json, sys, time
from pathlib import Path
import yaml
from micobot.dialog.understanding import OfflineParser
from micobot.taskfile import load_task
lines = []
for path in sorted(Path(sys.argv[1]).glob("corpus*.yaml")):
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    lines += yaml.load(path.read_text(encoding="utf-8"), Loader=loader)["lines"]
lines = lines[:: int(sys.argv[2])]
tasks = {x["task"]: load_task(x["task"]) for x in lines}
parsers = {name: OfflineParser(task) for name, task in tasks.items()}
parsers[lines[0]["task"]].parse("warm up the imports")
start = time.perf_counter()
for x in lines if sys.argv[3] == "parse" else ():
    parsers[x["task"]].parse(
        x["text"], pending=[s - 1 for s in x["pending"]], next_step=x["next"] - 1
    )
print(json.dumps({"lines": len(lines), "us": (time.perf_counter() - start) / len(lines) * 1e6}))
"""
_CACHEGRIND = ["valgrind", "--tool=cachegrind", "--cache-sim=no", "--cachegrind-out-file=/dev/null"]


def _run(src: Path, corpora: Path, every: int, mode: str, under: Sequence[str] = ()) -> Any:
    return subprocess.run(
        [*under, sys.executable, "-c", _ROUND, str(corpora), str(every), mode],
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONPATH": str(src), "PATH": "/usr/bin:/bin", "PYTHONHASHSEED": "0"},
    )


def _round(src: Path, corpora: Path) -> tuple[int, float]:
    got = json.loads(_run(src, corpora, 1, "parse").stdout.strip().splitlines()[-1])
    return int(got["lines"]), float(got["us"])


def _instructions(src: Path, corpora: Path, every: int) -> tuple[int, float]:
    """Lines parsed, and the instructions (millions) one costs."""
    # compiled once first, outside valgrind: a fresh export compiles its modules at its
    # first import, which would be counted in the set-up run and taken off the parse
    _run(src, corpora, every, "setup")
    counts = []
    for mode in ("setup", "parse"):
        out = _run(src, corpora, every, mode, _CACHEGRIND)
        refs = re.search(r"I\s+refs:\s+([\d,]+)", out.stderr)
        if refs is None:
            raise RuntimeError(f"no instruction count from valgrind:\n{out.stderr[-2000:]}")
        counts.append(int(refs[1].replace(",", "")))
        n = int(json.loads(out.stdout.strip().splitlines()[-1])["lines"])
    return n, (counts[1] - counts[0]) / n / 1e6


def main(
    against: Annotated[
        Path | None, typer.Option(help="An export of other code (its src/ is used).")
    ] = None,
    rounds: Annotated[int, typer.Option(min=1, help="Rounds per code, interleaved.")] = 3,
    instructions: Annotated[
        bool, typer.Option(help="Count instructions with valgrind instead of timing.")
    ] = False,
    every: Annotated[int, typer.Option(min=1, help="With --instructions: every n-th line.")] = 8,
) -> None:
    corpora = ROOT / "tests" / "dialog"
    codes = {"this checkout": ROOT / "src"}
    if against is not None:
        codes[str(against)] = against / "src"
    if instructions:
        if shutil.which("valgrind") is None:
            raise typer.BadParameter("--instructions needs valgrind (apt-get install valgrind)")
        counted = {name: _instructions(src, corpora, every) for name, src in codes.items()}
        for name, (n, mi) in counted.items():
            print(f"  {name}: {mi:.2f} M instructions a line ({n} lines, every {every}th)")
        if against is not None:
            mine, theirs = (mi for _, mi in counted.values())
            print(f"  ratio, this checkout / {against}: {mine / theirs:.2f}")
        return
    times: dict[str, list[float]] = {name: [] for name in codes}
    n = 0
    for _ in range(rounds):
        for name, src in codes.items():
            n, us = _round(src, corpora)
            times[name].append(us)
    print(f"{n} corpus lines, each parsed once per round by a fresh parser; {rounds} rounds")
    for name, got in times.items():
        rows = ", ".join(f"{t:.0f}" for t in got)
        print(f"  {name}: median {statistics.median(got):.0f} us a line (rounds: {rows})")
    if against is not None:
        mine, theirs = (statistics.median(t) for t in times.values())
        print(f"  ratio, this checkout / {against}: {mine / theirs:.2f}")


if __name__ == "__main__":
    typer.run(main)
