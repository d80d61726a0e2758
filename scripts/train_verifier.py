"""Fit the offline understanding's verifier on the calibration splits of the corpora.

    python scripts/train_verifier.py           # writes src/micobot/dialog/models/verifier.json
    python scripts/train_verifier.py --check   # exits 1 if the shipped verifier is not what
                                               # the calib lines and today's readings give

Only lines with ``split: calib`` are read. Those corpora's authors saw neither the parser nor
another corpus, and their lines are never used to write a rule or fit the act model (which
reads ``dev`` lines only): so the rules and the act model are as often wrong on them as on
the next person's words, which is what a confidence must learn. The test splits stay held
out, and the simulated person's phrase bank is never read. See docs/dialog.md.

The weights are refitted on every run; the threshold (the robot's operating point: below
it, it asks back) is kept from the shipped verifier unless ``--rethreshold`` is given:

    python scripts/train_verifier.py --rethreshold   # choose the threshold again

Chosen, it is the threshold of scores cross-validated by corpus (each corpus scored by a
verifier fitted on the others) whose cost, the share of lines asked back plus :data:`COST`
times the share of wrong commitments, is within one standard error of the cheapest (see
:func:`choose_threshold`). That cost is flat over a wide range, so a refit after a change
of rules moved the chosen threshold by more than the rules moved the readings (0.50 to
0.35 in round 12): a round of rules is measured at the operating point it found, and a new
operating point is a decision of its own. Every run prints what the rule would choose.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import typer

from micobot.dialog import actmodel, verifier
from micobot.dialog.acts import HumanAct
from micobot.dialog.scoring import corpus_lines
from micobot.dialog.understanding import OfflineParser
from micobot.taskfile import load_task

ROOT = Path(__file__).resolve().parent.parent
CORPORA = sorted((ROOT / "tests" / "dialog").glob("corpus*.yaml"))
OUT = ROOT / "src" / "micobot" / "dialog" / "models" / verifier.MODEL_FILE
C = 0.3
"""The regression's inverse regularisation (chosen by the cross-validated log-loss)."""
COST = 2.0
"""What a wrong commitment costs against one ask-back: the person must notice it, say so
and the robot undo and ask again (two exchanges at least) against one confirmation."""


@dataclass(frozen=True)
class Line:
    """A calib line with its candidates and which of them is right."""

    corpus: str
    text: str
    cands: list[verifier.Candidate]
    ctx: verifier.Context
    right: list[bool]


def calib_lines(paths: Sequence[Path] = CORPORA) -> list[tuple[str, dict[str, Any]]]:
    """Every calib line of the corpora, with its corpus, in file order."""
    return [(p.name, line) for p in paths for line in corpus_lines(p, "calib")]


def _right(c: verifier.Candidate, line: dict[str, Any]) -> bool:
    return (
        c.act.value == line["act"]
        and sorted(s + 1 for s in c.robot_steps) == sorted(line["robot"])
        and sorted(s + 1 for s in c.human_steps) == sorted(line["human"])
    )


def readings(lines: Sequence[tuple[str, dict[str, Any]]]) -> list[Line]:
    """Each line's candidates as the parser (rules and shipped act model) gives them."""
    parsers: dict[str, OfflineParser] = {}
    out = []
    for corpus, line in lines:
        parser = parsers.get(line["task"])
        if parser is None:
            parser = parsers[line["task"]] = OfflineParser(load_task(line["task"]), verify=False)
        got = parser.candidates(
            line["text"], pending=[s - 1 for s in line["pending"]], next_step=line["next"] - 1
        )
        if got is None:
            continue
        cands, ctx = got
        out.append(Line(corpus, line["text"], cands, ctx, [_right(c, line) for c in cands]))
    return out


def _fit(lines: Sequence[Line]) -> tuple[dict[str, float], float]:
    rows = [verifier.signals(c, x.ctx) for x in lines for c in x.cands]
    right = [ok for x in lines for ok in x.right]
    return verifier.fit(rows, right, c=C)


def _chosen(v: verifier.Verifier, x: Line) -> tuple[float, bool]:
    """The verifier's choice for a line: its score (1 for the rules' request of the robot,
    which the parser never asks back) and whether it is right."""
    scored = [
        (v.probability(verifier.signals(c, x.ctx)), -k, ok)
        for k, (c, ok) in enumerate(zip(x.cands, x.right, strict=True))
    ]
    p, k, ok = max(scored)
    chosen = x.cands[-k]
    asked_robot = chosen.act is HumanAct.REQUEST_ROBOT and chosen.source == "rules"
    return (1.0 if asked_robot else p), ok


def cross_validated(lines: Sequence[Line]) -> list[tuple[float, bool, bool]]:
    """Per line: the chosen candidate's score by a verifier fitted on the other corpora,
    whether it is right, and whether the rules' own reading is right."""
    out = []
    for corpus in sorted({x.corpus for x in lines}):
        weights, bias = _fit([x for x in lines if x.corpus != corpus])
        v = verifier.Verifier(weights, bias, 0.0, {})
        for x in lines:
            if x.corpus == corpus:
                p, ok = _chosen(v, x)
                out.append((p, ok, x.right[0]))
    return out


def curve(scored: Sequence[tuple[float, bool, bool]]) -> list[dict[str, float]]:
    """Right, wrong and unclear shares at each threshold from 0 to 0.95."""
    n = len(scored)
    rows = []
    for k in range(20):
        t = k / 20
        right = sum(ok for p, ok, _ in scored if p >= t)
        asked = sum(p < t for p, _, _ in scored)
        rows.append(
            {
                "threshold": t,
                "right": right / n,
                "wrong": (n - asked - right) / n,
                "unclear": asked / n,
            }
        )
    return rows


def choose_threshold(scored: Sequence[tuple[float, bool, bool]]) -> float:
    """The threshold of :func:`curve`'s grid to ship: the highest one, going up from the
    cheapest (asked back plus ``COST`` times the wrong commitments, per line), whose cost
    is within one paired standard error of the cheapest's (the one-standard-error rule,
    leaning to asking back). The cost is nearly flat over a wide range of thresholds, so
    its bare minimum moved with a few lines from refit to refit (0.30 to 0.50)."""
    grid = [k / 20 for k in range(20)]
    n = len(scored)
    costs = {t: [1.0 if p < t else (0.0 if ok else COST) for p, ok, _ in scored] for t in grid}
    mean = {t: sum(c) / n for t, c in costs.items()}
    cheapest = min(grid, key=lambda t: (mean[t], t))
    chosen = cheapest
    for t in (t for t in grid if t > cheapest):
        diff = [a - b for a, b in zip(costs[t], costs[cheapest], strict=True)]
        centre = sum(diff) / n
        error = math.sqrt(sum((d - centre) ** 2 for d in diff) / (n - 1) / n)
        if mean[t] - mean[cheapest] > error:
            break
        chosen = t
    return chosen


def train(lines: Sequence[Line], threshold: float | None = None) -> verifier.Verifier:
    """Weights fitted on ``lines``; the threshold given, or chosen if it is ``None``."""
    scored = cross_validated(lines)
    rows = curve(scored)
    chosen = choose_threshold(scored)
    if threshold is None:
        threshold = chosen
    weights, bias = _fit(lines)
    acts = actmodel.shipped()
    meta = {
        "c": C,
        "cost": COST,
        "lines": len(lines),
        "candidates": sum(len(x.cands) for x in lines),
        "corpora": sorted({x.corpus for x in lines}),
        "readings_sha256": verifier.readings_sha256([(x.text, x.cands) for x in lines]),
        "act_model_lines_sha256": acts.meta.get("lines_sha256") if acts else None,
        "rules_right_cv": sum(r for _, _, r in scored) / len(scored),
        "threshold_rule_cv": chosen,
        "curve_cv": [{k: round(v, 4) for k, v in r.items()} for r in rows],
    }
    return verifier.Verifier(weights, bias, threshold, meta)


def main(
    check: Annotated[
        bool, typer.Option(help="Compare with the shipped verifier; write nothing.")
    ] = False,
    rethreshold: Annotated[
        bool,
        typer.Option(help="Choose the threshold again (otherwise the shipped one is kept)."),
    ] = False,
) -> None:
    lines = readings(calib_lines())
    if not lines:
        print("no calib lines in the corpora")
        sys.exit(1)
    if check:  # the readings and the weights; the threshold's cross-validation is not redone
        shipped = verifier.Verifier.load(OUT)
        weights, _ = _fit(lines)
        hashed = verifier.readings_sha256([(x.text, x.cands) for x in lines])
        same = shipped.meta.get("readings_sha256") == hashed and all(
            abs(shipped.weights.get(k, 0.0) - w) < 1e-4 for k, w in weights.items()
        )
        print("the shipped verifier is up to date" if same else "the shipped verifier is stale")
        sys.exit(0 if same else 1)
    kept = None if rethreshold or not OUT.exists() else verifier.Verifier.load(OUT).threshold
    model = train(lines, kept)
    model.save(OUT)
    print(
        f"{OUT.relative_to(ROOT)}: {model.meta['lines']} calib lines, "
        f"{model.meta['candidates']} candidates, threshold {model.threshold:.2f}"
    )
    rule = model.meta["threshold_rule_cv"]
    how = "chosen" if kept is None else f"kept; the rule would choose {rule:.2f}"
    print(f"threshold {model.threshold:.2f} ({how})")
    print(f"cross-validated by corpus: the rules alone {model.meta['rules_right_cv']:.1%} right")
    for r in model.meta["curve_cv"]:
        mark = " <" if r["threshold"] == model.threshold else ""
        print(
            f"  threshold {r['threshold']:.2f}: right {r['right']:.1%}, wrong {r['wrong']:.1%}, "
            f"unclear {r['unclear']:.1%}{mark}"
        )


if __name__ == "__main__":
    typer.run(main)
