"""Score the offline parser on every labelled corpus, split by split.

    python scripts/corpus_scores.py                # dev and test of every corpus
    python scripts/corpus_scores.py --split test   # the held-out splits only
    python scripts/corpus_scores.py --rules        # the rules alone, without the act model
    python scripts/corpus_scores.py --no-verify    # the rules and the act model, no verifier
    python scripts/corpus_scores.py --whole --corpus 'unmerged/corpus-aq.yaml'   # on arrival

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
SPLITS = ("dev", "calib", "test")


def main(
    split: Annotated[
        str | None, typer.Option(help="dev, calib or test; all three if not given")
    ] = None,
    rules: Annotated[bool, typer.Option(help="the rules alone, without the act model")] = False,
    verify: Annotated[
        bool, typer.Option(help="choose and gate readings with the verifier (the default)")
    ] = True,
    corpus: Annotated[
        list[str] | None,
        typer.Option(help="a corpus file or pattern in tests/dialog (repeatable); all merged"),
    ] = None,
    whole: Annotated[
        bool, typer.Option(help="each corpus's lines together, whatever their split")
    ] = False,
) -> None:
    parsers: dict[str, OfflineParser] = {}

    def parser_for(task: str) -> OfflineParser:
        return parsers.setdefault(
            task, OfflineParser(load_task(task), acts=not rules, verify=verify and not rules)
        )

    table = Table("corpus", "split", "lines", "right", "wrong commitments")
    totals: dict[str, list[int]] = {}
    paths = CORPORA
    if corpus:
        paths = sorted({p for pattern in corpus for p in (ROOT / "tests" / "dialog").glob(pattern)})
        if not paths:
            raise typer.BadParameter(f"no corpus in tests/dialog matches {corpus}")
    parts: tuple[str | None, ...] = (None,) if whole else (split,) if split else SPLITS
    for path in paths:
        for part in parts:
            chosen = corpus_lines(path, part)
            if not chosen:
                continue
            got: Score = score_lines(chosen, parser_for)
            total = totals.setdefault(part or "whole", [0, 0, 0])
            total[0] += got.n
            total[1] += got.right
            total[2] += got.wrong
            table.add_row(
                path.stem,
                part or "whole",
                str(got.n),
                f"{got.right_share:.1%}",
                f"{got.wrong_share:.1%}",
            )
    for part, (n, right, wrong) in totals.items():
        table.add_row("all", part, str(n), f"{right / n:.1%}", f"{wrong / n:.1%}", style="bold")
    Console().print(table)


if __name__ == "__main__":
    typer.run(main)
