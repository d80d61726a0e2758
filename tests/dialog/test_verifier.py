"""The verifier: what it is fitted on, how it chooses a reading, and when the robot asks back."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from micobot.dialog import verifier
from micobot.dialog.acts import HumanAct
from micobot.dialog.understanding import OfflineParser
from micobot.taskfile import load_task
from tests.dialog import fitting

ROOT = Path(__file__).resolve().parents[2]
CAR = load_task("assemble_car")
GIFT = load_task("pack_gift_box")


def test_the_shipped_verifier_is_fitted_on_the_calib_lines_and_readings_as_they_are_now():
    """Change a rule, refit the act model or edit a calib line without refitting the
    verifier and this fails (``scripts/train_verifier.py``)."""
    fitting.assert_up_to_date("train_verifier.py")
    shipped = verifier.shipped()
    assert shipped is not None
    assert shipped.meta["lines"] > 1000
    assert 0.0 < shipped.threshold < 1.0


def test_the_verifier_reads_calib_lines_only_and_the_act_model_never_does():
    lines = fitting.script("train_verifier").calib_lines()
    assert lines
    assert all(line["split"] == "calib" for _, line in lines)
    dev = fitting.script("train_acts").dev_lines()
    calib_texts = {(line["task"], line["text"]) for _, line in lines}
    assert not calib_texts & {(line["task"], line["text"]) for line in dev}


def test_the_threshold_is_the_highest_within_a_standard_error_of_the_cheapest():
    """Cost per line: 1 asked back, 2 a wrong commitment. A threshold that only trades
    right readings for ask-backs as often as wrong commitments is kept within the noise; a
    clearly dearer one is not, nor one past it."""
    choose = fitting.script("train_verifier").choose_threshold
    # 200 lines read right, confidence 0.8; 20 wrong ones at 0.32; 20 right ones at 0.33
    base = [(0.8, True, True)] * 200
    scored = base + [(0.32, False, False)] * 20 + [(0.33, True, True)] * 20
    # up to 0.30 the 20 wrong cost 40; from 0.35 on, all 40 asked cost 40: a tie, so the
    # higher is taken, and it stops below 0.85, where the 200 right ones would be asked
    assert choose(scored) == 0.8
    # with 30 right ones at 0.33, asking them back costs 50 against 40: dearer by more
    # than the noise of 50 differing lines, so the cheapest (0.30) stays
    assert choose(base + [(0.32, False, False)] * 20 + [(0.33, True, True)] * 30) == 0.3
    # no wrong readings: nothing to gain by asking, and any ask-back costs
    assert choose(base) == 0.8  # every threshold up to 0.80 asks nobody back: a tie


@pytest.mark.parametrize(("rethreshold", "expected"), [(False, 0.65), (True, None)])
def test_a_refit_keeps_the_shipped_operating_point_unless_asked(
    tmp_path, monkeypatch, rethreshold, expected
):
    """A change of rules refits the weights at the robot's operating point; choosing a new
    one is a decision of its own (``--rethreshold``)."""
    trainer = fitting.script("train_verifier")
    out = tmp_path / "verifier.json"
    verifier.Verifier({"bias": 0.0}, 0.0, 0.65, {}).save(out)
    asked: list[float | None] = []

    def train(lines, threshold=None):
        asked.append(threshold)
        meta = {"lines": 1, "candidates": 1, "threshold_rule_cv": 0.3, "rules_right_cv": 0.5}
        return verifier.Verifier(
            {}, 0.0, 0.3 if threshold is None else threshold, meta | {"curve_cv": []}
        )

    monkeypatch.setattr(trainer, "OUT", out)
    monkeypatch.setattr(trainer, "ROOT", tmp_path)
    monkeypatch.setattr(trainer, "readings", lambda lines: ["a line"])
    monkeypatch.setattr(trainer, "calib_lines", lambda: [])
    monkeypatch.setattr(trainer, "train", train)
    trainer.main(check=False, rethreshold=rethreshold)
    assert asked == [expected]
    assert verifier.Verifier.load(out).threshold == (0.3 if rethreshold else 0.65)


def _fixed(
    weights: dict[str, float], bias: float = 0.0, threshold: float = 0.5
) -> verifier.Verifier:
    return verifier.Verifier(weights, bias, threshold, {})


def test_the_candidate_scored_highest_is_the_reading():
    """The rules' reading and the act model's second act (a refusal) for a plain yes: a
    verifier that trusts the rules keeps theirs, one that trusts the model's second choice
    takes it, each with its score as the confidence."""
    line = "Sure, I'll get the wheels."
    got = OfflineParser(CAR, verify=False).candidates(line, pending=[1], next_step=1)
    assert got is not None
    cands, _ = got
    assert [(c.source, c.act) for c in cands] == [
        ("rules", HumanAct.ACCEPT),
        ("model2", HumanAct.REJECT),
    ]
    sceptic = _fixed({"src=rules": 5.0, "src=model2": -5.0})
    kept = OfflineParser(CAR, verify=sceptic).parse(line, pending=[1], next_step=1)
    assert (kept.act, kept.human_steps) == (HumanAct.ACCEPT, (1,))
    assert kept.confidence > 0.99
    trusting = _fixed({"src=rules": -5.0, "src=model2": 5.0}, threshold=0.1)
    taken = OfflineParser(CAR, verify=trusting).parse(line, pending=[1], next_step=1)
    assert (taken.act, taken.human_steps) == (HumanAct.REJECT, (1,))
    assert taken.confidence > 0.99


def test_no_other_act_is_weighed_against_a_split_the_rules_read():
    got = OfflineParser(CAR, verify=False).candidates(
        "Please bring me the drill so that I can put on the wheels."
    )
    assert got is not None
    assert [c.source for c in got[0]] == ["rules"]
    assert got[0][0].act is HumanAct.PROPOSE_SPLIT


def test_below_the_threshold_the_robot_asks_back_with_the_steps_it_would_confirm():
    unsure = _fixed({}, bias=0.0, threshold=0.9)  # every candidate scores 0.5
    got = OfflineParser(GIFT, verify=unsure).parse(
        "Yeah I'll do the lid.", pending=[3], next_step=3
    )
    assert got.act is HumanAct.UNCLEAR
    assert got.human_steps == (3,)
    assert got.confidence == pytest.approx(0.5)
    sure = _fixed({}, bias=3.0, threshold=0.9)
    assert OfflineParser(GIFT, verify=sure).parse(
        "Yeah I'll do the lid.", pending=[3], next_step=3
    ).act is (HumanAct.ACCEPT)


def test_a_retraction_and_a_greeting_are_never_weighed():
    doubting = _fixed({}, bias=-5.0, threshold=0.5)
    parser = OfflineParser(CAR, verify=doubting)
    assert parser.parse("No, that's not what I said.", pending=[2], next_step=2).retracts
    assert parser.parse("Good morning, robot.").act is HumanAct.OTHER
    assert parser.candidates("Good morning, robot.") is None


def test_signals_name_the_candidate_its_source_and_the_models_opinion():
    cand = verifier.Candidate(HumanAct.REJECT, (), (2,), "rules", 0.75)
    ctx = verifier.Context("no way.", (2,), {"reject": 0.8, "accept": 0.2}, 1.0, False, cand.act)
    sig = verifier.signals(cand, ctx)
    assert sig["act=reject"] == 1.0
    assert sig["src=rules"] == 1.0
    assert sig["model_p"] == pytest.approx(0.8)
    assert sig["model_margin"] == pytest.approx(0.6)
    assert sig["model_agrees"] == 1.0
    assert sig["rules_confidence"] == 0.75
    silent = verifier.signals(cand, verifier.Context("no way.", (2,), None, 1.0, False, cand.act))
    assert "model_p" not in silent
    assert silent["model_silent"] == 1.0


def test_save_and_load_keep_every_weight(tmp_path: Path):
    v = _fixed({"act=accept": 0.25, "model_p": -1.5}, 0.125, 0.45)
    v.save(tmp_path / "v.json")
    back = verifier.Verifier.load(tmp_path / "v.json")
    assert back == v


@settings(max_examples=150, deadline=None)
@given(
    st.text(max_size=80),
    st.lists(st.integers(0, 7), max_size=3),
    st.integers(0, 7),
)
def test_any_line_gets_a_confidence_in_the_unit_interval(text: str, pending: list[int], nxt: int):
    got = OfflineParser(CAR).parse(text, pending=pending, next_step=nxt)
    assert 0.0 <= got.confidence <= 1.0
    if got.act is HumanAct.UNCLEAR:
        assert set(got.human_steps) | set(got.robot_steps) <= set(range(len(CAR.steps)))
