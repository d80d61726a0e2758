"""How well an understanding reads labelled lines: the corpora's scorer.

A line is read right when its act and both sides' steps are the labelled ones; a wrong
commitment is a wrong reading that is not ``unclear`` (the robot would act on it instead
of asking back). Used by ``tests/dialog/test_corpus.py`` and ``scripts/corpus_scores.py``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from micobot.dialog.acts import HumanAct
from micobot.dialog.understanding import OfflineParser
from micobot.taskfile import load_task
from micobot.yamldata import load_yaml

__all__ = ["Score", "corpus_lines", "score_lines"]


@dataclass(frozen=True)
class Score:
    """Of ``n`` lines, how many were read right and how many were wrong commitments."""

    n: int
    right: int
    wrong: int

    @property
    def right_share(self) -> float:
        return self.right / self.n if self.n else 0.0

    @property
    def wrong_share(self) -> float:
        return self.wrong / self.n if self.n else 0.0


def corpus_lines(path: Path, split: str | None = None) -> list[dict[str, Any]]:
    """The labelled lines of a corpus file (``tests/dialog/corpus*.yaml``), of one split."""
    data = load_yaml(path.read_text(encoding="utf-8"))
    return [x for x in data["lines"] if split is None or x["split"] == split]


def score_lines(
    lines: Iterable[Mapping[str, Any]],
    parser_for: Callable[[str], OfflineParser] | None = None,
) -> Score:
    """Score ``lines`` (steps 1-based, as the corpora write them) with a parser per task."""
    parsers: dict[str, OfflineParser] = {}

    def default(task: str) -> OfflineParser:
        return parsers.setdefault(task, OfflineParser(load_task(task)))

    parser_for = parser_for or default
    n = right = wrong = 0
    for x in lines:
        got = parser_for(x["task"]).parse(
            x["text"], pending=[s - 1 for s in x["pending"]], next_step=x["next"] - 1
        )
        ok = (
            got.act.value == x["act"]
            and sorted(s + 1 for s in got.robot_steps) == sorted(x["robot"])
            and sorted(s + 1 for s in got.human_steps) == sorted(x["human"])
        )
        n += 1
        right += ok
        wrong += not ok and got.act is not HumanAct.UNCLEAR
    return Score(n, right, wrong)
