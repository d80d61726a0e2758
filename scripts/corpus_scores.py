"""Score the offline parser on every labelled corpus, split by split.

    python scripts/corpus_scores.py                # dev and test of every corpus
    python scripts/corpus_scores.py --split test   # the held-out splits only
    python scripts/corpus_scores.py --rules        # the rules alone, without the act model
    python scripts/corpus_scores.py --no-verify    # the rules and the act model, no verifier

Right: act and steps both as labelled. Wrong: a wrong reading that is not ``unclear``.
The figures in docs/dialog.md come from this script.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from micobot.dialog.scoring import Score, corpus_lines, score_lines
from micobot.dialog.understanding import OfflineParser
from micobot.taskfile import load_task

ROOT = Path(__file__).resolve().parent.parent
CORPORA = sorted((ROOT / "tests" / "dialog").glob("corpus*.yaml"))


def main(
    split: Annotated[
        str | None, typer.Option(help="dev, calib or test; all three if not given")
    ] = None,
    rules: Annotated[bool, typer.Option(help="the rules alone, without the act model")] = False,
    verify: Annotated[
        bool, typer.Option(help="choose and gate readings with the verifier (the default)")
    ] = True,
) -> None:
    parsers: dict[str, OfflineParser] = {}

    def parser_for(task: str) -> OfflineParser:
        return parsers.setdefault(
            task, OfflineParser(load_task(task), acts=not rules, verify=verify and not rules)
        )

    table = Table("corpus", "split", "lines", "right", "wrong commitments")
    totals: dict[str, list[int]] = {}
    for path in CORPORA:
        for part in (split,) if split else ("dev", "calib", "test"):
            chosen = corpus_lines(path, part)
            if not chosen:
                continue
            got: Score = score_lines(chosen, parser_for)
            total = totals.setdefault(part, [0, 0, 0])
            total[0] += got.n
            total[1] += got.right
            total[2] += got.wrong
            table.add_row(
                path.stem, part, str(got.n), f"{got.right_share:.1%}", f"{got.wrong_share:.1%}"
            )
    for part, (n, right, wrong) in totals.items():
        table.add_row("all", part, str(n), f"{right / n:.1%}", f"{wrong / n:.1%}", style="bold")
    Console().print(table)


if __name__ == "__main__":
    typer.run(main)
