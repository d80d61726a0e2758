"""p_H: the Beta posterior shaded by sentiment, and the fixed ablation."""

from __future__ import annotations

import numpy as np
import pytest

from micobot.dialog.acts import HumanAct
from micobot.helpfulness import BetaSentimentHelpfulness, FixedHelpfulness


def test_refusals_lower_and_acceptances_raise_the_estimate():
    est = BetaSentimentHelpfulness()
    start = est.p_help
    assert start == 0.5
    low = est.observe(HumanAct.REJECT, 0.0, answered_request=True)
    lower = est.observe(HumanAct.REJECT, 0.0, answered_request=True)
    assert start > low > lower
    assert est.observe(HumanAct.ACCEPT, 0.0, answered_request=True) > lower
    assert est.history == [start, low, lower, est.p_help]


def test_the_estimate_converges_to_the_acceptance_rate():
    rng = np.random.default_rng(0)
    for p in (0.1, 0.5, 0.9):
        est = BetaSentimentHelpfulness()
        for _ in range(400):
            act = HumanAct.ACCEPT if rng.random() < p else HumanAct.REJECT
            est.observe(act, 0.0, answered_request=True)
        assert abs(est.p_help - p) < 0.07


def test_sentiment_shades_the_estimate():
    kind, rude = BetaSentimentHelpfulness(), BetaSentimentHelpfulness()
    kind.observe(HumanAct.SMALLTALK, 0.8, answered_request=False)
    rude.observe(HumanAct.SMALLTALK, -0.8, answered_request=False)
    assert kind.p_help > 0.5 > rude.p_help


def test_acts_outside_an_answer_do_not_count_as_answers():
    est = BetaSentimentHelpfulness()
    est.observe(HumanAct.REJECT, 0.0, answered_request=False)  # "no" to nothing asked
    assert est.p_help == 0.5


def test_the_estimate_is_clipped():
    est = BetaSentimentHelpfulness()
    for _ in range(500):
        est.observe(HumanAct.REJECT, -1.0, answered_request=True)
    assert est.p_help == 0.02
    eager = BetaSentimentHelpfulness()
    for _ in range(500):
        eager.observe(HumanAct.ACCEPT, 1.0, answered_request=True)
    assert eager.p_help == 0.98


def test_fixed_helpfulness_never_moves():
    est = FixedHelpfulness(0.7)
    for act in HumanAct:
        assert est.observe(act, -1.0, answered_request=True) == 0.7
    with pytest.raises(ValueError, match="p_help must be"):
        FixedHelpfulness(0.0)
    with pytest.raises(ValueError, match="pseudo-counts"):
        BetaSentimentHelpfulness(prior=(0.0, 1.0))
