"""The offline parser on people's words it was not written from (tests/dialog/corpus.yaml).

The corpus was written for issue 15 from how people talk, not from the simulated person's
phrase bank or the parser's templates. ``dev`` lines may guide the parser's rules; ``test``
lines are held out and only measured. The floors below are regression guards at today's
figures (docs/dialog.md), not the issue's bar of 90%: a change that loses ground fails.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import pytest
import yaml

from micobot.dialog.acts import HumanAct
from micobot.dialog.understanding import OfflineParser
from micobot.taskfile import load_task

CORPUS = Path(__file__).with_name("corpus.yaml")


@cache
def lines() -> list[dict[str, Any]]:
    data = yaml.safe_load(CORPUS.read_text(encoding="utf-8"))
    return list(data["lines"])


def score(split: str) -> tuple[float, float]:
    """Act and steps both right, and wrong commitments (wrong and not ``unclear``)."""
    parsers: dict[str, OfflineParser] = {}
    right = wrong = n = 0
    for x in (x for x in lines() if x["split"] == split):
        parser = parsers.setdefault(x["task"], OfflineParser(load_task(x["task"])))
        got = parser.parse(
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
    return right / n, wrong / n


def test_the_corpus_is_large_split_and_labelled_with_known_acts():
    assert len(lines()) >= 300
    splits = {x["split"] for x in lines()}
    assert splits == {"dev", "test"}
    acts = {a.value for a in HumanAct}
    assert all(x["act"] in acts for x in lines())
    texts = [(x["task"], x["text"]) for x in lines()]
    assert len(set(texts)) == len(texts)


@pytest.mark.parametrize(
    ("split", "right_at_least", "wrong_at_most"), [("dev", 0.82, 0.17), ("test", 0.64, 0.36)]
)
def test_the_parser_holds_its_ground_on_the_corpus(split, right_at_least, wrong_at_most):
    right, wrong = score(split)
    assert right >= right_at_least, right
    assert wrong <= wrong_at_most, wrong
