"""Fit the learned act model on the development splits of the labelled corpora.

    python scripts/train_acts.py            # writes src/micobot/dialog/models/acts.npz
    python scripts/train_acts.py --check    # exits 1 if the shipped model is not what the
                                            # corpora's dev lines give now

Only lines with ``split: dev`` are read, and the paper's own lines (``tests/dialog/paper.yaml``,
from which the rules were written): the test and calib splits stay held out, and the
simulated person's phrase bank (``people/phrases.yaml``) is never read. See docs/dialog.md.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from micobot.dialog import actmodel
from micobot.dialog.scoring import corpus_lines
from micobot.dialog.understanding import OfflineParser
from micobot.taskfile import load_task

ROOT = Path(__file__).resolve().parent.parent
CORPORA = sorted((ROOT / "tests" / "dialog").glob("corpus*.yaml"))
PAPER = ROOT / "tests" / "dialog" / "paper.yaml"
OUT = ROOT / "src" / "micobot" / "dialog" / "models" / actmodel.MODEL_FILE


def dev_lines(paths: list[Path] = CORPORA) -> list[dict[str, Any]]:
    """Every dev line of the corpora, in file order, then the paper's lines."""
    paper = [{**line, "split": "dev"} for line in corpus_lines(PAPER)]
    return [line for path in paths for line in corpus_lines(path, "dev")] + paper


def examples(lines: list[dict[str, Any]]) -> list[tuple[list[str], str]]:
    """(features, act) per line, read as the parser reads an utterance."""
    parsers: dict[str, OfflineParser] = {}
    out = []
    for line in lines:
        parser = parsers.get(line["task"])
        if parser is None:
            parser = parsers[line["task"]] = OfflineParser(load_task(line["task"]), acts=False)
        clean = parser.cleaned(line["text"])
        pending = [s - 1 for s in line["pending"]]
        out.append(
            (actmodel.features(parser.masked(clean), actmodel.context(pending)), line["act"])
        )
    return out


def train(lines: list[dict[str, Any]]) -> actmodel.ActModel:
    model = actmodel.fit(examples(lines))
    meta = dict(model.meta)
    meta["corpora"] = [p.name for p in CORPORA] + [PAPER.name]
    meta["lines_sha256"] = actmodel.lines_sha256(lines)
    return actmodel.ActModel(model.classes, model.index, model.weights, model.bias, meta)


def main(
    check: Annotated[
        bool, typer.Option(help="Compare with the shipped model; write nothing.")
    ] = False,
) -> None:
    lines = dev_lines()
    model = train(lines)
    if check:
        shipped = actmodel.ActModel.load(OUT)
        same = (
            shipped.meta.get("lines_sha256") == model.meta["lines_sha256"]
            and shipped.classes == model.classes
            and shipped.index == model.index
            and np.allclose(shipped.weights, model.weights, atol=1e-4)
        )
        print("the shipped act model is up to date" if same else "the shipped act model is stale")
        sys.exit(0 if same else 1)
    model.save(OUT)
    print(f"{OUT.relative_to(ROOT)}: {len(lines)} dev lines, {len(model.index)} features")


if __name__ == "__main__":
    typer.run(main)
