"""Estimating p_H, the probability that the human agrees when asked (paper, Sec. IV-B).

The offline estimator (DESIGN.md) is a Beta–Bernoulli posterior over this person's answers
to requests for help, shifted by the sentiment of everything they say: a positive remark
("thanks", "good job") adds ``sentiment * weight`` pseudo-acceptances, a negative one as
many pseudo-refusals. The estimate is the posterior mean clipped to [0.02, 0.98], so that
Eq. 1's weight ``alpha / p_H`` stays finite. Refusals are carried by the dialog act, not
by the lexicon, which scores "No, I am busy, do it yourself." as neutral.

A refusal's positive words ("Oh great, another chore. No.", "Thanks, but no") count for
nothing: they are sarcasm or politeness, not willingness.

The prior is Jeffreys' Beta(1/2, 1/2) and a fully positive or negative remark is worth a
quarter of an answer. With Beta(1, 1) and half an answer per remark, the estimate trailed
the person's running acceptance rate (the paper's reference) by 0.20-0.28 in the
benchmark; with these, by 0.15-0.21, and MICoBot's success did not change
(docs/results.md).

:class:`FixedHelpfulness` keeps p_H constant: the paper's "w/o p_H" ablation. Every
estimator keeps its history of estimates for the log.
"""

from __future__ import annotations

from typing import Protocol

from micobot.dialog.acts import HumanAct

LOW, HIGH = 0.02, 0.98
"""The bounds p_H is clipped to, so that Eq. 1's weight ``alpha / p_H`` stays finite."""


class HelpfulnessEstimator(Protocol):
    """Estimates p_H from the dialog so far (``history``: every estimate, for the log)."""

    history: list[float]

    @property
    def p_help(self) -> float: ...

    def reset(self) -> None: ...

    def observe(
        self, act: HumanAct, sentiment: float, *, answered_request: bool, text: str = ""
    ) -> float:
        """Take in one human utterance (its act, sentiment and words); return the estimate."""
        ...


class BetaSentimentHelpfulness:
    """A Beta posterior over accept/refuse answers, shaded by sentiment.

    Args:
        prior: Pseudo-counts (acceptances, refusals) before the first answer (Jeffreys').
        sentiment_weight: Pseudo-counts one fully positive (or negative) remark is worth.
        offer_weight: Pseudo-acceptances an offer (volunteering, proposing a split) is worth.
    """

    def __init__(
        self,
        prior: tuple[float, float] = (0.5, 0.5),
        sentiment_weight: float = 0.25,
        offer_weight: float = 0.5,
    ) -> None:
        if min(prior) <= 0:
            raise ValueError(f"prior pseudo-counts must be positive, got {prior}")
        self.prior, self.sentiment_weight, self.offer_weight = prior, sentiment_weight, offer_weight
        self.reset()

    def reset(self) -> None:
        self.accepts, self.refusals = self.prior
        self.history: list[float] = [self.p_help]

    @property
    def p_help(self) -> float:
        return min(HIGH, max(LOW, self.accepts / (self.accepts + self.refusals)))

    def observe(
        self, act: HumanAct, sentiment: float, *, answered_request: bool, text: str = ""
    ) -> float:
        if answered_request and act is HumanAct.ACCEPT:
            self.accepts += 1.0
        elif answered_request and act is HumanAct.REJECT:
            self.refusals += 1.0
        elif act in (HumanAct.VOLUNTEER, HumanAct.PROPOSE_SPLIT):
            self.accepts += self.offer_weight  # an offer says about half what agreeing does
        shade = max(-1.0, min(1.0, sentiment)) * self.sentiment_weight
        if act is HumanAct.REJECT:
            shade = min(shade, 0.0)  # "Oh great, another chore. No.": sarcasm, not help
        if shade > 0:
            self.accepts += shade
        else:
            self.refusals -= shade
        self.history.append(self.p_help)
        return self.p_help


class FixedHelpfulness:
    """p_H held constant (the "w/o p_H" ablation)."""

    def __init__(self, p_help: float = 0.5) -> None:
        if not LOW <= p_help <= 1.0:
            raise ValueError(f"p_help must be in [{LOW}, 1], got {p_help}")
        self._p = p_help
        self.reset()

    def reset(self) -> None:
        self.history: list[float] = [self._p]

    @property
    def p_help(self) -> float:
        return self._p

    def observe(
        self, act: HumanAct, sentiment: float, *, answered_request: bool, text: str = ""
    ) -> float:
        self.history.append(self._p)
        return self._p
