"""How likely a reading of an utterance is right: the offline understanding's confidence.

The rules (:mod:`micobot.dialog.understanding`) give one reading of a line and the learned
act model (:mod:`micobot.dialog.actmodel`) an opinion of its act; neither knows how often it
is wrong. This module scores each candidate reading (the rules' own, and the act model's
first and second choices given the steps the words name) with a logistic regression over a
few dozen signals: which act the reading is and who proposed it, how sure the act model is
of it, whether the two agree, what was pending, how long and how hedged the line is. The
candidate scored highest is taken; its score is the reading's confidence, and below the
fitted threshold the robot asks back instead of committing anyone.

The regression is fitted with scikit-learn by ``scripts/train_verifier.py`` on the
``calib`` lines of the labelled corpora: lines of authors whose words neither the rules nor
the act model were ever written or fitted from, so that the rules are wrong there as often
as on the next person's words. Its threshold is chosen on those lines' cross-validated
scores. The weights ship as ``models/verifier.json`` with the hashes of the lines and of the
readings they were fitted on; reading a line is one dot product per candidate.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache, cached_property
from importlib import resources
from pathlib import Path
from typing import Any

from micobot.dialog import actmodel
from micobot.dialog.acts import HumanAct

MODEL_FILE = "verifier.json"
"""The shipped verifier, in :mod:`micobot.dialog.models`."""

ACTS = tuple(a for a in HumanAct if a is not HumanAct.UNCLEAR)

_HEDGE = re.compile(
    r"\b(?:maybe|perhaps|i guess|i suppose|not sure|i think|kind of|sort of|probably|"
    r"might|unless|if)\b"
)
_CONTRAST = re.compile(r"\b(?:but|though|although|except|only|just|instead|rather)\b")
_NEGATION = re.compile(rf"\b(?:{'|'.join(sorted(actmodel.NEGATORS | {'none'}))})\b")
_SARCASM = re.compile(r"\b(?:oh|yeah right|sure,? because|great|wonderful|joy|lovely)\b")
_SENTENCE_END = re.compile(r"[.!?]+(?:\s|$)")


@dataclass(frozen=True)
class Candidate:
    """One reading of a line, with where it came from.

    Attributes:
        act: The reading's act.
        robot_steps: Its steps for the robot (0-based).
        human_steps: Its steps for the person.
        source: ``rules`` for the rules' reading; ``model1``/``model2`` for the act model's
            first and second choice of act.
        rules_confidence: The rules' own confidence in their reading (for their candidate).
    """

    act: HumanAct
    robot_steps: tuple[int, ...]
    human_steps: tuple[int, ...]
    source: str
    rules_confidence: float = 1.0


@dataclass(frozen=True)
class Context:
    """What the verifier knows about the line and the conversation around a candidate."""

    clean: str
    pending: tuple[int, ...]
    opinion: Mapping[str, float] | None  # the act model's probabilities, if it spoke
    known: float  # the share of the line's words the act model knows
    corrected: bool  # the line corrects itself ("..., no wait, ...")
    rules_act: HumanAct
    roles: frozenset[str] = frozenset()  # who acts in the line's clauses, as the rules read them
    clauses: int = 1
    polarity: str = "none"  # the answer's polarity as the cues read it: yes, no or none

    @cached_property
    def roles_key(self) -> str:
        return "+".join(sorted(self.roles)) or "none"

    @cached_property
    def ranked(self) -> tuple[float, float]:
        """The act model's two highest probabilities."""
        top = sorted(self.opinion.values(), reverse=True) if self.opinion else []
        return (top[0] if top else 0.0), (top[1] if len(top) > 1 else 0.0)

    @cached_property
    def model_act(self) -> str | None:
        opinion = self.opinion
        return max(opinion, key=opinion.__getitem__) if opinion else None

    @cached_property
    def line_signals(self) -> dict[str, float]:
        """The signals of the line and the conversation, the same for every candidate."""
        clean = self.clean
        out = {
            f"pending={min(len(self.pending), 2)}": 1.0,
            f"roles={self.roles_key}": 1.0,
            "clauses": float(min(self.clauses, 4)),
            "log_words": math.log1p(len(clean.split())),
            "question_mark": float("?" in clean),
            "sentences": float(min(len(_SENTENCE_END.findall(clean)), 4)),
            "corrected": float(self.corrected),
            "hedge": float(bool(_HEDGE.search(clean))),
            "contrast": float(bool(_CONTRAST.search(clean))),
            "negations": float(min(len(_NEGATION.findall(clean)), 3)),
            "sarcasm_cue": float(bool(_SARCASM.search(clean))),
        }
        if self.opinion is not None:
            out["model_top"] = self.ranked[0]
            out["model_agrees"] = float(self.model_act == self.rules_act.value)
            out["known"] = self.known
        else:
            out["model_silent"] = 1.0
        return out


def signals(cand: Candidate, ctx: Context) -> dict[str, float]:
    """The candidate's signals, by name (absent ones are 0)."""
    act = cand.act.value
    pending = min(len(ctx.pending), 2)
    out: dict[str, float] = {
        **ctx.line_signals,
        f"act={act}": 1.0,
        f"src={cand.source}": 1.0,
        f"src={cand.source}&act={act}": 1.0,
        f"pending={pending}&act={act}": 1.0,
        f"roles={ctx.roles_key}&act={act}": 1.0,
        f"polarity={ctx.polarity}&act={act}": 1.0,
    }
    if cand.source == "rules":
        out["rules_confidence"] = cand.rules_confidence
    opinion = ctx.opinion
    if opinion is not None:
        p = opinion.get(act, 0.0)
        first, second = ctx.ranked
        out["model_p"] = p
        # the act model is over-sure of lines unlike its own ("1.0" for a misreading): its
        # log-odds count up to odds of 50 to 1
        out["model_logit"] = max(-4.0, min(4.0, math.log(max(p, 1e-6) / max(1.0 - p, 1e-6))))
        out["model_margin"] = p - (second if p >= first else first)
        out[f"act={act}&model_p"] = p
        agrees = ctx.model_act == act
        out[f"src={cand.source}&act={act}&model_agrees"] = float(agrees)
    steps = set(cand.robot_steps) | set(cand.human_steps)
    asked = set(ctx.pending)
    out["robot_steps"] = float(min(len(cand.robot_steps), 4))
    out["human_steps"] = float(min(len(cand.human_steps), 4))
    if asked and steps:
        out["steps_all_pending"] = float(steps == asked)
        out["steps_part_pending"] = float(bool(steps & asked) and steps < asked)
        out["steps_outside_pending"] = float(bool(steps - asked))
    return out


@dataclass(frozen=True)
class Verifier:
    """A fitted logistic regression of whether a candidate reading is right.

    Attributes:
        weights: Each signal's weight (signals not listed weigh nothing).
        bias: The intercept.
        threshold: Below this probability the chosen reading is ``unclear``.
        meta: How it was made: the lines' and readings' hashes, the regularisation, the
            cross-validated figures the threshold was chosen from.
    """

    weights: dict[str, float]
    bias: float
    threshold: float
    meta: dict[str, Any]

    def probability(self, sig: Mapping[str, float]) -> float:
        z = self.bias + sum(v * self.weights.get(k, 0.0) for k, v in sig.items())
        return 1.0 / (1.0 + math.exp(-max(min(z, 40.0), -40.0)))

    def save(self, path: Path) -> None:
        data = {
            "bias": self.bias,
            "threshold": self.threshold,
            "weights": dict(sorted(self.weights.items())),
            "meta": self.meta,
        }
        path.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n", encoding="utf-8")

    @classmethod
    def load(cls, path: Path) -> Verifier:
        data = json.loads(path.read_text(encoding="utf-8"))
        return cls(
            weights={str(k): float(v) for k, v in data["weights"].items()},
            bias=float(data["bias"]),
            threshold=float(data["threshold"]),
            meta=dict(data["meta"]),
        )


@cache
def shipped() -> Verifier | None:
    """The verifier shipped with the package (one per process), or ``None`` if missing."""
    ref = resources.files("micobot.dialog.models").joinpath(MODEL_FILE)
    if not ref.is_file():
        return None
    with resources.as_file(ref) as path:
        return Verifier.load(path)


def fit(
    rows: Sequence[Mapping[str, float]], right: Sequence[bool], *, c: float = 1.0
) -> tuple[dict[str, float], float]:
    """The weights and intercept of a logistic regression of ``right`` on ``rows``."""
    from sklearn.feature_extraction import DictVectorizer
    from sklearn.linear_model import LogisticRegression

    vec = DictVectorizer(sparse=False, sort=True)
    x = vec.fit_transform(list(rows))
    clf = LogisticRegression(C=c, max_iter=5000, tol=1e-8)
    clf.fit(x, list(right))
    names = [str(n) for n in vec.get_feature_names_out()]
    weights = {n: float(w) for n, w in zip(names, clf.coef_[0], strict=True)}
    return weights, float(clf.intercept_[0])


def readings_sha256(readings: Sequence[tuple[str, Sequence[Candidate]]]) -> str:
    """A hash of the candidates the rules and the act model give the fitting lines: change
    a rule or refit the act model and the verifier is stale."""
    digest = hashlib.sha256()
    for text, cands in readings:
        key = [
            text,
            [
                [c.act.value, c.robot_steps, c.human_steps, c.source, c.rules_confidence]
                for c in cands
            ],
        ]
        digest.update(json.dumps(key).encode())
    return digest.hexdigest()
