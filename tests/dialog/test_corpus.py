"""The offline parser on people's words it was not written from.

Twenty-three corpora, by twenty-three authors, written for issue 15 from how people talk,
not from the simulated person's phrase bank or the parser's templates: ``corpus.yaml`` (409 lines),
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
in-lab study, by a sixteenth). Six more, ``corpus-q.yaml`` to ``corpus-v.yaml`` (480 lines
each, by six more authors under the same rules: older people at home, speech through a
recogniser, speakers of English as a second language, families in a field trial, a paid
online study, a company's demo day), are split ``calib`` and ``test`` instead;
``corpus-w.yaml`` (480 lines by a twenty-third author, participants of a lab's user study
in a mock apartment), ``corpus-y.yaml`` (a twenty-fifth: a rehabilitation clinic's pilot,
patients, carers and therapists, who often speak for the person they came with) and
``corpus-z.yaml`` (a twenty-sixth: households in eight English-speaking regions), and
``corpus-x.yaml`` (a twenty-fourth: an online study answering videos of the robot),
``corpus-aa.yaml`` and ``corpus-ab.yaml`` (a twenty-seventh and twenty-eighth: a usability
lab and family homes, in only the six hardest kinds, 80 lines each) in thirds, ``dev``,
``calib`` and ``test``.
``dev`` lines may guide the parser's rules and fit the act model; ``calib`` lines fit only
the verifier (``scripts/train_verifier.py``); ``test`` lines are held out and only
measured. The floors below are regression guards a little under today's figures
(docs/dialog.md), not the issue's bar of 90%: a change that loses ground fails.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import pytest

from micobot.dialog.acts import HumanAct
from micobot.dialog.scoring import corpus_lines, score_lines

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
    "corpus-q.yaml",
    "corpus-r.yaml",
    "corpus-s.yaml",
    "corpus-t.yaml",
    "corpus-u.yaml",
    "corpus-v.yaml",
    "corpus-w.yaml",
    "corpus-x.yaml",
    "corpus-y.yaml",
    "corpus-z.yaml",
    "corpus-aa.yaml",
    "corpus-ab.yaml",
)
CALIBRATION = CORPORA[-12:]
"""Corpora with a ``calib`` split: read only by ``scripts/train_verifier.py``, never by a
rule or the act model (a line they share with an older corpus keeps its split)."""


@cache
def lines(corpus: str = "corpus.yaml") -> list[dict[str, Any]]:
    return corpus_lines(Path(__file__).with_name(corpus))


def score(split: str, corpus: str = "corpus.yaml") -> tuple[float, float]:
    """Act and steps both right, and wrong commitments (wrong and not ``unclear``)."""
    got = score_lines(x for x in lines(corpus) if x["split"] == split)
    return got.right_share, got.wrong_share


@pytest.mark.parametrize("corpus", CORPORA)
def test_the_corpus_is_large_split_and_labelled_with_known_acts(corpus):
    assert len(lines(corpus)) >= 300
    splits = {x["split"] for x in lines(corpus)}
    if corpus in CALIBRATION:
        assert {"calib", "test"} <= splits <= {"dev", "calib", "test"}
    else:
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
        ("corpus.yaml", "dev", 0.98, 0.02),
        ("corpus.yaml", "test", 0.89, 0.08),
        ("corpus-b.yaml", "dev", 0.95, 0.04),
        ("corpus-b.yaml", "test", 0.88, 0.08),
        ("corpus-c.yaml", "dev", 0.96, 0.03),
        ("corpus-c.yaml", "test", 0.84, 0.12),
        ("corpus-d.yaml", "dev", 0.94, 0.05),
        ("corpus-d.yaml", "test", 0.83, 0.14),
        ("corpus-e.yaml", "dev", 0.93, 0.05),
        ("corpus-e.yaml", "test", 0.85, 0.12),
        ("corpus-f.yaml", "dev", 0.96, 0.03),
        ("corpus-f.yaml", "test", 0.86, 0.11),
        ("corpus-g.yaml", "dev", 0.96, 0.03),
        ("corpus-g.yaml", "test", 0.85, 0.09),
        ("corpus-h.yaml", "dev", 0.94, 0.05),
        ("corpus-h.yaml", "test", 0.87, 0.10),
        ("corpus-i.yaml", "dev", 0.91, 0.06),
        ("corpus-i.yaml", "test", 0.90, 0.08),
        ("corpus-j.yaml", "dev", 0.94, 0.05),
        ("corpus-j.yaml", "test", 0.84, 0.12),
        ("corpus-k.yaml", "dev", 0.95, 0.03),
        ("corpus-k.yaml", "test", 0.86, 0.11),
        ("corpus-l.yaml", "dev", 0.93, 0.06),
        ("corpus-l.yaml", "test", 0.86, 0.11),
        ("corpus-m.yaml", "dev", 0.95, 0.05),
        ("corpus-m.yaml", "test", 0.80, 0.15),
        ("corpus-n.yaml", "dev", 0.89, 0.07),
        ("corpus-n.yaml", "test", 0.83, 0.12),
        ("corpus-o.yaml", "dev", 0.94, 0.05),
        ("corpus-o.yaml", "test", 0.86, 0.10),
        ("corpus-p.yaml", "dev", 0.95, 0.05),
        ("corpus-p.yaml", "test", 0.91, 0.08),
        ("corpus-q.yaml", "calib", 0.87, 0.09),
        ("corpus-q.yaml", "test", 0.88, 0.08),
        ("corpus-r.yaml", "calib", 0.87, 0.10),
        ("corpus-r.yaml", "test", 0.86, 0.12),
        ("corpus-s.yaml", "calib", 0.88, 0.10),
        ("corpus-s.yaml", "test", 0.83, 0.13),
        ("corpus-t.yaml", "calib", 0.89, 0.09),
        ("corpus-t.yaml", "test", 0.88, 0.09),
        ("corpus-u.yaml", "calib", 0.82, 0.14),
        ("corpus-u.yaml", "test", 0.86, 0.10),
        ("corpus-v.yaml", "calib", 0.86, 0.11),
        ("corpus-v.yaml", "test", 0.88, 0.10),
        ("corpus-w.yaml", "dev", 0.94, 0.04),
        ("corpus-w.yaml", "calib", 0.88, 0.09),
        ("corpus-w.yaml", "test", 0.92, 0.07),
        ("corpus-x.yaml", "dev", 0.92, 0.03),
        ("corpus-x.yaml", "calib", 0.89, 0.05),
        ("corpus-x.yaml", "test", 0.92, 0.06),
        ("corpus-y.yaml", "dev", 0.92, 0.06),
        ("corpus-y.yaml", "calib", 0.84, 0.13),
        ("corpus-y.yaml", "test", 0.87, 0.09),  # round 11: 139 -> 138 of 157 (the refit)
        ("corpus-z.yaml", "dev", 0.96, 0.02),
        ("corpus-z.yaml", "calib", 0.89, 0.08),
        ("corpus-z.yaml", "test", 0.91, 0.08),
        ("corpus-aa.yaml", "dev", 0.83, 0.09),
        ("corpus-aa.yaml", "calib", 0.72, 0.15),
        ("corpus-aa.yaml", "test", 0.76, 0.13),
        ("corpus-ab.yaml", "dev", 0.85, 0.08),
        ("corpus-ab.yaml", "calib", 0.77, 0.13),
        ("corpus-ab.yaml", "test", 0.80, 0.13),
    ],
)
def test_the_parser_holds_its_ground_on_the_corpus(corpus, split, right_at_least, wrong_at_most):
    right, wrong = score(split, corpus)
    assert right >= right_at_least, right
    assert wrong <= wrong_at_most, wrong
