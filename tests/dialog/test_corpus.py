"""The offline parser on people's words it was not written from.

Sixteen corpora, by sixteen authors, written for issue 15 from how people talk, not from the
simulated person's phrase bank or the parser's templates: ``corpus.yaml`` (409 lines),
``corpus-b.yaml`` (640 lines, 16 kinds; its author saw neither the parser nor the first
corpus), ``corpus-c.yaml`` (720 lines in six voices, by a third author),
``corpus-d.yaml`` (640 lines in nine voices, by a fourth, who saw no other corpus),
``corpus-e.yaml`` (640 lines in ten voices, a speech recogniser's among them, by a fifth,
who saw only the task files and the paper; measured whole before any rule was read from it)
``corpus-f.yaml`` (480 lines, the issue's kinds only, eight voices, by a sixth author
under the same rules; measured whole likewise) and ``corpus-g.yaml`` (480 lines, likewise,
by a seventh), ``corpus-h.yaml`` and ``corpus-i.yaml`` (480 lines each, likewise, by an
eighth and a ninth, in eight voices each), and ``corpus-j.yaml`` (480 lines in standard
English only, by a tenth), ``corpus-k.yaml`` and ``corpus-l.yaml`` (480 lines each, standard
English spoken aloud and typed into a chat, by an eleventh and a twelfth), ``corpus-m.yaml``
and ``corpus-n.yaml`` (480 lines each, standard English in a home trial and an online demo,
by a thirteenth and a fourteenth), ``corpus-o.yaml`` (480 lines of the kinds the issue
names as hard, by a fifteenth) and ``corpus-p.yaml`` (480 lines by participants of an
in-lab study, by a sixteenth).
``dev`` lines may guide the parser's rules; ``test`` lines are held out and only
measured. The floors below are regression guards a little under today's figures
(docs/dialog.md), not the issue's bar of 90%: a change that loses ground fails.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import pytest
import yaml

from micobot.dialog.acts import HumanAct
from micobot.dialog.scoring import score_lines

CORPORA = (
    "corpus.yaml",
    "corpus-b.yaml",
    "corpus-c.yaml",
    "corpus-d.yaml",
    "corpus-e.yaml",
    "corpus-f.yaml",
    "corpus-g.yaml",
    "corpus-h.yaml",
    "corpus-i.yaml",
    "corpus-j.yaml",
    "corpus-k.yaml",
    "corpus-l.yaml",
    "corpus-m.yaml",
    "corpus-n.yaml",
    "corpus-o.yaml",
    "corpus-p.yaml",
)


@cache
def lines(corpus: str = "corpus.yaml") -> list[dict[str, Any]]:
    data = yaml.safe_load(Path(__file__).with_name(corpus).read_text(encoding="utf-8"))
    return list(data["lines"])


def score(split: str, corpus: str = "corpus.yaml") -> tuple[float, float]:
    """Act and steps both right, and wrong commitments (wrong and not ``unclear``)."""
    got = score_lines(x for x in lines(corpus) if x["split"] == split)
    return got.right_share, got.wrong_share


@pytest.mark.parametrize("corpus", CORPORA)
def test_the_corpus_is_large_split_and_labelled_with_known_acts(corpus):
    assert len(lines(corpus)) >= 300
    splits = {x["split"] for x in lines(corpus)}
    assert splits == {"dev", "test"}
    acts = {a.value for a in HumanAct}
    assert all(x["act"] in acts for x in lines(corpus))
    texts = [(x["task"], x["text"]) for x in lines(corpus)]
    assert len(set(texts)) == len(texts)


def test_a_line_in_two_corpora_is_in_the_same_split():
    """Short answers ("Nope.", "Later.") occur in more than one; a line held out in one is
    held out in all, so no test line is tuned on through another corpus."""
    seen: dict[str, str] = {}
    shared = 0
    for corpus in CORPORA:
        for x in lines(corpus):
            text = x["text"].lower()
            shared += text in seen
            assert seen.setdefault(text, x["split"]) == x["split"], x["text"]
    assert shared


@pytest.mark.parametrize(
    ("corpus", "split", "right_at_least", "wrong_at_most"),
    [
        ("corpus.yaml", "dev", 0.95, 0.05),
        ("corpus.yaml", "test", 0.82, 0.18),
        ("corpus-b.yaml", "dev", 0.93, 0.07),
        ("corpus-b.yaml", "test", 0.87, 0.13),
        ("corpus-c.yaml", "dev", 0.91, 0.09),
        ("corpus-c.yaml", "test", 0.82, 0.18),
        ("corpus-d.yaml", "dev", 0.89, 0.10),
        ("corpus-d.yaml", "test", 0.79, 0.20),
        ("corpus-e.yaml", "dev", 0.76, 0.23),
        ("corpus-e.yaml", "test", 0.76, 0.24),
        ("corpus-f.yaml", "dev", 0.83, 0.17),
        ("corpus-f.yaml", "test", 0.77, 0.23),
        ("corpus-g.yaml", "dev", 0.82, 0.18),
        ("corpus-g.yaml", "test", 0.77, 0.22),
        ("corpus-h.yaml", "dev", 0.71, 0.27),
        ("corpus-h.yaml", "test", 0.80, 0.19),
        ("corpus-i.yaml", "dev", 0.78, 0.22),
        ("corpus-i.yaml", "test", 0.78, 0.21),
        ("corpus-j.yaml", "dev", 0.82, 0.17),
        ("corpus-j.yaml", "test", 0.80, 0.19),
        ("corpus-k.yaml", "dev", 0.87, 0.12),
        ("corpus-k.yaml", "test", 0.85, 0.15),
        ("corpus-l.yaml", "dev", 0.81, 0.18),
        ("corpus-l.yaml", "test", 0.81, 0.18),
        ("corpus-m.yaml", "dev", 0.85, 0.14),
        ("corpus-m.yaml", "test", 0.78, 0.21),
        ("corpus-n.yaml", "dev", 0.82, 0.18),
        ("corpus-n.yaml", "test", 0.79, 0.20),
        ("corpus-o.yaml", "dev", 0.82, 0.17),
        ("corpus-o.yaml", "test", 0.82, 0.18),
        ("corpus-p.yaml", "dev", 0.89, 0.10),
        ("corpus-p.yaml", "test", 0.86, 0.13),
    ],
)
def test_the_parser_holds_its_ground_on_the_corpus(corpus, split, right_at_least, wrong_at_most):
    right, wrong = score(split, corpus)
    assert right >= right_at_least, right
    assert wrong <= wrong_at_most, wrong
