"""Compare two versions of the offline parser, line by line, on the labelled corpora.

    python scripts/compare_parsers.py --against ../other-checkout/src
    python scripts/compare_parsers.py --against SRC \
        --corpus corpus.yaml --corpus 'corpus-[b-v].yaml'
    python scripts/compare_parsers.py --against SRC --split calib

Each version reads every line of the split in a process of its own (this checkout's
``src``, and ``SRC`` on the other's ``PYTHONPATH``), with the corpora of this checkout, and
only counts are printed, never a line: how many lines each version reads right (act and
steps), how many wrong commitments each makes (a wrong reading that is not ``unclear``),
and the lines one version reads right and the other does not, with an exact binomial test
on those discordant pairs. The held-out comparisons in docs/dialog.md are this script's, on
the test splits of the 22 oldest corpora (the second command).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Annotated

import typer
from scipy.stats import binomtest

ROOT = Path(__file__).resolve().parent.parent
CORPORA = ROOT / "tests" / "dialog"

_CHILD = r"""
import json, sys
from pathlib import Path
from micobot.dialog.acts import HumanAct
from micobot.dialog.scoring import corpus_lines
from micobot.dialog.understanding import OfflineParser
from micobot.taskfile import load_task

paths, split = json.loads(sys.argv[1]), sys.argv[2]
parsers = {}
out = []
for path in paths:
    for x in corpus_lines(Path(path), split):
        task = x["task"]
        parser = parsers.get(task) or parsers.setdefault(task, OfflineParser(load_task(task)))
        pending = [s - 1 for s in x["pending"]]
        got = parser.parse(x["text"], pending=pending, next_step=x["next"] - 1)
        ok = (
            got.act.value == x["act"]
            and sorted(s + 1 for s in got.robot_steps) == sorted(x["robot"])
            and sorted(s + 1 for s in got.human_steps) == sorted(x["human"])
        )
        out.append([Path(path).name, ok, not ok and got.act is not HumanAct.UNCLEAR])
print(json.dumps(out))
"""


def readings(src: Path, paths: list[Path], split: str) -> list[tuple[str, bool, bool]]:
    """Per line of ``paths``'s ``split``, read by the parser under ``src``: its corpus,
    whether it is right, and whether it is a wrong commitment."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    args = [sys.executable, "-c", _CHILD, json.dumps([str(p) for p in paths]), split]
    done = subprocess.run(args, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise typer.BadParameter(f"the parser under {src} failed:\n{done.stderr[-2000:]}")
    return [(c, bool(ok), bool(wrong)) for c, ok, wrong in json.loads(done.stdout)]


def _p(wins: int, losses: int) -> str:
    return f"{binomtest(wins, wins + losses).pvalue:.2g}" if wins + losses else "—"


def main(
    against: Annotated[Path, typer.Option(help="Another checkout's src: the version before.")],
    split: Annotated[str, typer.Option(help="dev, calib or test.")] = "test",
    corpus: Annotated[
        list[str] | None,
        typer.Option(help="A corpus file name or pattern in tests/dialog (repeatable)."),
    ] = None,
) -> None:
    patterns = corpus or ["corpus*.yaml"]
    paths = sorted({p for pattern in patterns for p in CORPORA.glob(pattern)})
    if not paths:
        raise typer.BadParameter(
            f"no corpus in {CORPORA} matches {patterns}", param_hint="--corpus"
        )
    if not (against / "micobot").is_dir():
        raise typer.BadParameter(f"{against} holds no micobot package", param_hint="--against")
    before = readings(against.resolve(), paths, split)
    now = readings(ROOT / "src", paths, split)
    if len(before) != len(now):
        raise typer.BadParameter("the two versions read different numbers of lines")
    n = len(now)
    gained = sum(1 for b, a in zip(before, now, strict=True) if a[1] and not b[1])
    lost = sum(1 for b, a in zip(before, now, strict=True) if b[1] and not a[1])
    avoided = sum(1 for b, a in zip(before, now, strict=True) if b[2] and not a[2])
    new = sum(1 for b, a in zip(before, now, strict=True) if a[2] and not b[2])
    right_b, right_a = sum(b[1] for b in before), sum(a[1] for a in now)
    wrong_b, wrong_a = sum(b[2] for b in before), sum(a[2] for a in now)
    print(f"{n} {split} lines of {len(paths)} corpora; before: {against}, now: {ROOT / 'src'}")
    print(
        f"right: {right_b / n:.1%} -> {right_a / n:.1%} "
        f"({gained} gained, {lost} lost, p {_p(gained, lost)})"
    )
    print(
        f"wrong commitments: {wrong_b / n:.1%} -> {wrong_a / n:.1%} "
        f"({avoided} avoided, {new} new, p {_p(avoided, new)})"
    )
    asked_b, asked_a = n - right_b - wrong_b, n - right_a - wrong_a
    print(f"asked back: {asked_b / n:.1%} -> {asked_a / n:.1%}")


if __name__ == "__main__":
    typer.run(main)
