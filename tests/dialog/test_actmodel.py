"""The learned act model: what it is fitted on, how it is read, and where it may speak."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from micobot.dialog import actmodel
from micobot.dialog.acts import HumanAct
from micobot.dialog.understanding import OfflineParser
from micobot.taskfile import load_task
from tests.dialog import fitting

ROOT = Path(__file__).resolve().parents[2]
CAR = load_task("assemble_car")


def _model(scores: dict[str, dict[str, float]], bias: dict[str, float]) -> actmodel.ActModel:
    classes = tuple(a.value for a in HumanAct if a is not HumanAct.UNCLEAR)
    vocab = sorted(scores)
    weights = np.array([[scores[f].get(c, 0.0) for c in classes] for f in vocab])
    return actmodel.ActModel(
        classes,
        {f: i for i, f in enumerate(vocab)},
        weights.reshape(len(vocab), len(classes)),
        np.array([bias.get(c, 0.0) for c in classes]),
        {},
    )


def test_the_shipped_model_is_fitted_on_the_corpora_dev_lines_as_they_are_now():
    """Edit a dev line without refitting and this fails (``scripts/train_acts.py``)."""
    fitting.assert_up_to_date("train_acts.py")
    shipped = actmodel.shipped()
    assert shipped is not None
    assert shipped.meta["lines"] > 1000
    assert set(shipped.meta["corpora"]) >= {"corpus-c.yaml", "corpus-d.yaml"}


def test_the_fitting_script_reads_dev_lines_only():
    train_acts = fitting.script("train_acts")
    lines = train_acts.dev_lines()
    assert lines
    assert all(line["split"] == "dev" for line in lines)
    assert all("phrases" not in p.name for p in train_acts.CORPORA)


def test_save_and_load_keep_every_probability(tmp_path: Path):
    model = _model({"w=yes": {"accept": 2.0}, "w=no": {"reject": 2.5}}, {"other": 0.3})
    model.save(tmp_path / "m.npz")
    back = actmodel.ActModel.load(tmp_path / "m.npz")
    for feats in (["w=yes"], ["w=no", "w=yes"], ["w=unknown"], []):
        a, b = model.probabilities(feats), back.probabilities(feats)
        assert a.keys() == b.keys()
        assert all(abs(a[k] - b[k]) < 1e-6 for k in a)


@given(st.text(max_size=80), st.sampled_from(["none", "one", "many"]))
def test_probabilities_are_a_distribution_for_any_line(text: str, ctx: str):
    model = actmodel.shipped()
    assert model is not None
    probs = model.probabilities(actmodel.features(text.lower(), ctx))
    assert abs(sum(probs.values()) - 1.0) < 1e-9
    assert all(0.0 <= p <= 1.0 for p in probs.values())
    assert 0.0 <= model.known(actmodel.features(text.lower(), ctx)) <= 1.0


def test_things_are_masked_so_one_pattern_covers_every_object():
    parser = OfflineParser(CAR, acts=False)
    assert parser.masked("bring the wheels") == parser.masked("bring the drill")
    assert "thing" in parser.masked("bring the wheels")


def test_the_model_fills_a_gap_the_rules_leave():
    """A grunt the rules cannot place, to a pending request: the model's acceptance."""
    sure = _model({"w=mmkay": {"accept": 6.0}}, {})
    line = "Mmkay."
    # the rules alone cannot place it: to a pending request, they ask back
    assert OfflineParser(CAR, acts=False).parse(line, pending=[3], next_step=3).act is (
        HumanAct.UNCLEAR
    )
    got = OfflineParser(CAR, acts=sure, verify=False).parse(line, pending=[3], next_step=3)
    assert got.act is HumanAct.ACCEPT
    assert got.human_steps == (3,)
    assert got.confidence > 0.7


def test_the_model_never_overrules_what_the_rules_commit_to():
    """ "Sure, I'll... oh, no, I can't": a bag of words says yes; the rules read the
    correction, and theirs is the reading (without the verifier, which weighs the two)."""
    fooled = _model({"w=sure": {"accept": 9.0}, "w=i": {"accept": 3.0}}, {})
    got = OfflineParser(CAR, acts=fooled, verify=False).parse(
        "Sure, I'll... oh, no, I can't hold the drill.", pending=[6, 7], next_step=6
    )
    assert got.act is HumanAct.REJECT


@pytest.mark.parametrize("known", [0.0, 0.5])
def test_a_model_that_does_not_know_the_words_stays_silent(known: float):
    """ "Mmkay" unknown to the model: its opinion does not count."""
    model = _model({"w=other": {"accept": 6.0}}, {"accept": 6.0 * (1 - known)})
    got = OfflineParser(CAR, acts=model, verify=False).parse("Mmkay.", pending=[3], next_step=3)
    assert got.act is HumanAct.UNCLEAR  # the rules' own reading: they ask back
