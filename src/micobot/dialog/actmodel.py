"""A learned second opinion on an utterance's dialog act.

The offline understanding reads clauses, roles and steps with rules
(:mod:`micobot.dialog.understanding`); rules written from a few hundred lines fit those lines
better than the next person's. This module weighs the same utterance another way: a
multinomial logistic regression over its words, word pairs and letter groups, with the
things it names masked (so "bring the bowl" and "bring the drill" are one pattern) and the
conversation's context (did the robot just ask for nothing, one step or several?).

The model is fitted with scikit-learn on the development splits of the project's own
labelled corpora (``tests/dialog/corpus*.yaml``), never on their test splits and never on
the simulated person's phrase bank, by ``scripts/train_acts.py``; the fitted weights ship as
``models/acts.npz``, with the hashes of the lines they were fitted on. Reading one
utterance is a dictionary look-up per feature and one sum, so it costs tens of
microseconds and needs no scikit-learn at run time.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cache, lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

MODEL_FILE = "acts.npz"
"""The shipped model, in :mod:`micobot.dialog.models`."""

_WORD = re.compile(r"[a-z0-9']+|[?!]")
_SCOPE = re.compile(r"[a-z0-9']+|[?!,.;:]")
NEGATORS = frozenset(["not", "no", "never", "nothing", "nope", "nah"])
"""Words that open a negation's scope."""


def context(pending: Sequence[int]) -> str:
    """The conversation's state as the model sees it: what the robot has just asked for."""
    return "none" if not pending else ("one" if len(pending) == 1 else "many")


def features(masked: str, ctx: str) -> list[str]:
    """The features of a normalised utterance whose named things read ``thing``/``step``.

    Words, word pairs (with the sentence's start and end), letter groups of three to five
    inside words, the first word, each word joined with the context, the context alone, and
    the words after a negation to the end of its clause.
    """
    words = _WORD.findall(masked)
    out = [f"ctx={ctx}"]
    if not words:
        return [*out, "empty"]
    padded = ["<s>", *words, "</s>"]
    out.extend(f"w={w}" for w in words)
    out.extend(f"b={a}_{b}" for a, b in itertools.pairwise(padded))
    out.extend(f"x={ctx}_{w}" for w in words)
    out.append(f"first={words[0]}")
    # words in a negation's scope, to the end of its clause ("i will not bring it": "bring"
    # negated), so that a refusal is not the bag of its acceptance's words
    negated = False
    for token in _SCOPE.findall(masked):
        if token in NEGATORS:
            negated = True
        elif token in ",.;:?!":
            negated = False
        elif negated:
            out.append(f"n={token}")
    for w in words:
        out.extend(_letter_groups(w))
    return list(dict.fromkeys(out))


@lru_cache(maxsize=8192)  # words repeat from line to line: each word's groups made once
def _letter_groups(word: str) -> tuple[str, ...]:
    """The letter groups of three to five of ``<word>``, in order."""
    marked = f"<{word}>"
    return tuple(f"c={marked[i : i + n]}" for n in (3, 4, 5) for i in range(len(marked) - n + 1))


@dataclass(frozen=True)
class ActModel:
    """A fitted linear model of the act.

    Attributes:
        classes: The acts it tells apart, in the order of its scores.
        index: Each feature's row in ``weights``.
        weights: One row of per-class weights per feature.
        bias: The per-class intercepts.
        meta: How it was made: the corpora's hashes, the lines, the regularisation.
    """

    classes: tuple[str, ...]
    index: dict[str, int]
    weights: np.ndarray
    bias: np.ndarray
    meta: dict[str, Any]

    def probabilities(self, feats: Iterable[str]) -> dict[str, float]:
        """The probability of each act, given the utterance's features."""
        get = self.index.get
        rows = [i for f in feats if (i := get(f)) is not None]
        scores = self.bias + (self.weights[rows].sum(axis=0) if rows else 0.0)
        scores = np.exp(scores - scores.max())
        probs = scores / scores.sum()
        return dict(zip(self.classes, (float(p) for p in probs), strict=True))

    def known(self, feats: Iterable[str]) -> float:
        """The share of the utterance's words the model has weights for (1.0 for none):
        its opinion of a line whose words it never saw is worth little."""
        words = [f for f in feats if f.startswith("w=")]
        return sum(f in self.index for f in words) / len(words) if words else 1.0

    def save(self, path: Path) -> None:
        vocab = sorted(self.index, key=self.index.__getitem__)
        np.savez_compressed(
            path,
            weights=self.weights.astype(np.float32),
            bias=self.bias.astype(np.float64),
            vocab=np.array(vocab, dtype=np.str_),
            classes=np.array(self.classes, dtype=np.str_),
            meta=np.array(json.dumps(self.meta, sort_keys=True)),
        )

    @classmethod
    def load(cls, path: Path) -> ActModel:
        with np.load(path, allow_pickle=False) as data:
            vocab = [str(v) for v in data["vocab"]]
            return cls(
                classes=tuple(str(c) for c in data["classes"]),
                index={v: i for i, v in enumerate(vocab)},
                weights=np.asarray(data["weights"], dtype=np.float64),
                bias=np.asarray(data["bias"], dtype=np.float64),
                meta=json.loads(str(data["meta"])),
            )


@cache
def shipped() -> ActModel | None:
    """The model shipped with the package (one per process), or ``None`` if it is missing."""
    ref = resources.files("micobot.dialog.models").joinpath(MODEL_FILE)
    if not ref.is_file():
        return None
    with resources.as_file(ref) as path:
        return ActModel.load(path)


def lines_sha256(lines: Sequence[dict[str, Any]]) -> str:
    """A hash of the labelled lines a model is fitted on (text, context and label)."""
    digest = hashlib.sha256()
    for line in lines:
        key = [line["task"], line["pending"], line["next"], line["text"], line["act"]]
        digest.update(json.dumps(key).encode())
    return digest.hexdigest()


def fit(
    examples: Sequence[tuple[list[str], str]], *, c: float = 0.5, min_count: int = 2
) -> ActModel:
    """Fit the model on (features, act) pairs with scikit-learn.

    Features seen fewer than ``min_count`` times are left out (they would mostly memorise
    single lines and make the shipped file large).
    """
    from sklearn.feature_extraction import DictVectorizer
    from sklearn.linear_model import LogisticRegression

    counts: dict[str, int] = {}
    for feats, _ in examples:
        for f in feats:
            counts[f] = counts.get(f, 0) + 1
    kept = [{f: 1.0 for f in feats if counts[f] >= min_count} for feats, _ in examples]
    vec = DictVectorizer(sparse=True, sort=True)
    x = vec.fit_transform(kept)
    y = [act for _, act in examples]
    clf = LogisticRegression(C=c, max_iter=5000, tol=1e-6)
    clf.fit(x, y)
    vocab = list(vec.get_feature_names_out())
    return ActModel(
        classes=tuple(str(k) for k in clf.classes_),
        index={str(v): i for i, v in enumerate(vocab)},
        weights=np.asarray(clf.coef_.T, dtype=np.float64),
        bias=np.asarray(clf.intercept_, dtype=np.float64),
        meta={"c": c, "min_count": min_count, "lines": len(examples)},
    )
