"""Metrics: a sweep's episode records turned into the paper's figures, per task and method.

The task's name in the figures (``task_label``) carries its non-default alpha and person:
episodes of another variant are another row, and RECB's share is taken per variant.
Families of simulated people are summarised apart (:func:`summarise_families`).

An episode in which any language part fell back to the offline engine is not the method
it was asked for: it is shown apart, as ``method (fell back)``, never under the method's
own name, and a resumed sweep runs it again (:func:`fell_back`).

Every method is compared with MICoBot as the paper's Table III does: Fisher's exact test
on success, the Mann-Whitney U test on the person's effort (two-sided, scipy), and a
Wilson interval for each success rate (scipy's, computed here at 95%: :func:`wilson`).
A difference whose p-value is not below :data:`ALPHA` is a tie.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from micobot.llm.client import fell_back

ALPHA = 0.05
"""The significance level below which a difference is a lead or a trail, not a tie."""
REFERENCE = "micobot"


def task_label(task: str, alpha: float | None, bonuses: str) -> str:
    """The task as the tables name it, with its non-default alpha and person, if any:
    ``pour_package (alpha 1, bonuses max)``."""
    extras = [f"alpha {alpha:g}"] if alpha is not None else []
    if bonuses != "add":
        extras.append(f"bonuses {bonuses}")
    return f"{task} ({', '.join(extras)})" if extras else task


def record_label(r: dict[str, Any]) -> str:
    """The task of an episode record as the tables name it (see ``task_label``)."""
    return task_label(r["task"], r.get("alpha"), r.get("bonuses", "add"))


FELL_BACK = " (fell back)"
"""What a method's row is called for its episodes in which some language part fell back."""


def method_label(r: dict[str, Any]) -> str:
    """The method of an episode record as the tables name it: ``micobot@llm``, or
    ``micobot@llm (fell back)`` when a language part fell back."""
    engine = r.get("engine", "offline")
    method = r["method"] if engine == "offline" else f"{r['method']}@{engine}"
    return method + FELL_BACK if fell_back(r.get("summary", {})) else method


def summarise(records: Iterable[dict[str, Any]]) -> dict[str, dict[str, dict[str, Any]]]:
    """Per task and method: the paper's metrics, overall and per human setting.

    ``success_per_effort`` is the success rate (%) per second of human effort (Table II).
    ``p_help_mae`` is the mean absolute error of the robot's p_H against the person's true
    p_help, over every estimate (methods that estimate p_H only); ``p_help_mae_running``
    against the share of requests the person accepted so far, after each answer (the
    paper's reference, for which it reports 0.11).
    """
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in records:
        groups[(record_label(r), method_label(r))].append(r)
    out: dict[str, dict[str, dict[str, Any]]] = defaultdict(dict)
    rows_of: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for (task, method), unordered in sorted(groups.items()):
        # workers finish in any order: sum in key order, so that the figures are the same
        # to the last digit however the sweep ran
        rows = sorted(unordered, key=lambda r: str(r.get("key", "")))
        settings: dict[str, list[dict[str, Any]]] = defaultdict(list)
        for r in rows:
            settings[f"{r['mood']} {r['p_help']:g}"].append(r)
        rows_of[(task, method)] = rows
        out[task][method] = {
            **_metrics(rows),
            "settings": {name: _metrics(rs) for name, rs in sorted(settings.items())},
        }
    for (task, method), rows in rows_of.items():
        reference = rows_of.get((task, REFERENCE))
        if reference is not None and method != REFERENCE:
            out[task][method]["vs_micobot"] = compare(rows, reference)
    return dict(out)


def summarise_families(
    records: Iterable[dict[str, Any]],
) -> dict[str, dict[str, dict[str, dict[str, Any]]]]:
    """:func:`summarise` for each family of simulated people, by the name the sweep gave
    it (``legacy`` for records without one)."""
    families: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in records:
        families[str(r.get("people", "legacy"))].append(r)
    return {name: summarise(rs) for name, rs in sorted(families.items())}


def family_labels(records: Iterable[dict[str, Any]]) -> dict[str, list[str]]:
    """For each family name, the ``name@version`` labels its records carry (one, unless a
    folder holds episodes of two versions)."""
    labels: dict[str, set[str]] = defaultdict(set)
    for r in records:
        labels[str(r.get("people", "legacy"))].add(str(r.get("person", "legacy@1")))
    return {name: sorted(found) for name, found in sorted(labels.items())}


def compare(rows: Sequence[dict[str, Any]], reference: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """A method's episodes against the reference's (MICoBot's): Fisher's exact test on
    success, Mann-Whitney U on the person's effort, and the verdict at :data:`ALPHA`.

    ``verdict`` is ``leads`` or ``trails`` (the method against the reference, on
    success) when Fisher's p is below :data:`ALPHA`, else ``ties``.
    """
    from scipy import stats  # here, not at the top: a sweep's workers never test (0.8 s)

    k, n = sum(bool(r["summary"]["success"]) for r in rows), len(rows)
    k0, n0 = sum(bool(r["summary"]["success"]) for r in reference), len(reference)
    _, fisher_p = stats.fisher_exact([[k, n - k], [k0, n0 - k0]])
    efforts = [float(r["summary"]["human_effort_s"]) for r in rows]
    efforts0 = [float(r["summary"]["human_effort_s"]) for r in reference]
    if len(set(efforts) | set(efforts0)) > 1:
        effort_p = float(stats.mannwhitneyu(efforts, efforts0, alternative="two-sided").pvalue)
    else:
        effort_p = 1.0  # every episode took the same effort: nothing to tell apart
    verdict = "ties"
    if fisher_p < ALPHA:
        verdict = "leads" if k / n > k0 / n0 else "trails"
    return {
        "successes": k,
        "episodes": n,
        "fisher_p": float(fisher_p),
        "effort_median_s": float(np.median(efforts)),
        "effort_median_micobot_s": float(np.median(efforts0)),
        "effort_p": effort_p,
        "verdict": verdict,
    }


Z_95 = 1.959963984540054
"""``scipy.special.ndtri(0.975)``, the two-sided 95% normal quantile (a test checks it;
``statistics.NormalDist().inv_cdf(0.975)`` is one ulp off)."""


def wilson(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval of a success rate: scipy's ``binomtest(successes, n)
    .proportion_ci(confidence, method="wilson")``.

    At 95% it is computed here, with scipy's own operations in scipy's order (Newcombe
    1998), so the floats are scipy's (a hypothesis test compares them): a sweep's summary
    then imports ``scipy.stats`` (0.4 to 0.7 s) only for the tests between methods, and a
    sweep of one method not at all. Any other confidence asks scipy.

    Raises:
        ValueError: unless ``0 <= successes <= n``.
    """
    if not 0 <= successes <= n:
        raise ValueError(f"a success count must be in [0, n], got {successes} of {n}")
    if n == 0:
        return (0.0, 1.0)
    if confidence != 0.95:
        from scipy import stats

        ci = stats.binomtest(successes, n).proportion_ci(
            confidence_level=confidence, method="wilson"
        )
        return (float(ci.low), float(ci.high))
    z = Z_95
    p = successes / n
    denom = 2 * (n + z**2)
    center = (2 * n * p + z**2) / denom
    q = 1 - p
    delta = z / denom * math.sqrt(4 * n * p * q + z**2)
    low = 0.0 if successes == 0 else center - delta
    high = 1.0 if successes == n else center + delta
    return (float(low), float(high))


def _metrics(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    s = [r["summary"] for r in rows]

    def mean(key: str) -> float | None:
        values = [x[key] for x in s if x.get(key) is not None]
        return float(np.mean(values)) if values else None

    success = float(np.mean([x["success"] for x in s]))
    low, high = wilson(sum(bool(x["success"]) for x in s), len(s))
    effort = mean("human_effort_s") or 0.0
    errors = [abs(e - r["p_help"]) for r in rows for e in r.get("p_help_estimates", [])]
    running = [abs(e - rate) for r in rows for e, rate in r.get("p_help_vs_acceptance", [])]
    return {
        "episodes": len(rows),
        "success_rate": success,
        "success_ci": [low, high],
        "steps_completed": float(np.mean([x["steps_completed"] / x["steps_total"] for x in s])),
        "human_share": mean("human_share"),
        "human_effort_s": effort,
        "success_per_effort": 100 * success / effort if effort > 0 else None,
        "help_requests": mean("help_requests"),
        "initial_acceptance": mean("initial_acceptance"),
        "acceptance_after_negotiation": mean("acceptance_after_negotiation"),
        "robot_initiated": mean("robot_initiated"),
        "human_initiated": mean("human_initiated"),
        "initiative_shifts": mean("initiative_shifts"),
        "faults": mean("faults"),
        "repeat_requests": mean("repeat_requests"),
        "most_repeats_in_a_row": max(
            (int(x.get("most_repeats_in_a_row") or 0) for x in s), default=0
        ),
        "name_switches": mean("name_switches"),
        "unanswered_parts": mean("unanswered_parts"),
        "llm_calls": mean("llm_calls"),
        "llm_tokens": mean("llm_tokens"),
        "p_help_mae": float(np.mean(errors)) if errors else None,
        "p_help_mae_running": float(np.mean(running)) if running else None,
    }
