"""The paper's Table I and Table III from a study's database, and its Fig. 6 (Likert bars).

Per condition: entire-task success, % of steps completed, % of steps done by the person,
the share of participants preferring it, and each Likert item (mean and standard
deviation). Against the reference condition (the design's first): Fisher's exact test on
success (trials as independent, as the paper did), and Wilcoxon's signed-rank test on the
paired measures (steps completed, human share, each Likert item: one pair per participant
who finished both trials). The preference carries a two-sided binomial test against 50 %
(the paper reports the share only). Only finished trials count; a trial that ended in an
error, a trial whose language model failed and fell back to the offline engine (it is not
the condition it is named for), and a participant who did not finish are counted and
reported, never silently dropped.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from micobot.errors import StoreError
from micobot.study.design import parse_design
from micobot.study.store import Store


@dataclass(frozen=True)
class _Trial:
    participant: int
    condition: str
    task: str
    success: bool
    completed_pct: float
    human_pct: float


def analyze(store: Store) -> dict[str, Any]:
    """The tables as plain data (what ``study analyze --json`` prints).

    Raises:
        StoreError: when the database holds no study.
    """
    row = store.design()
    if row is None:
        raise StoreError(f"{store.url} holds no study: run `micobot study serve` or `simulate`")
    design = parse_design(row.text, f"{store.url} (design {row.name})").design
    names = [c.name for c in design.conditions]
    ref = names[0]
    people = {p.id: p for p in store.participants()}
    trials: list[_Trial] = []
    errors = 0
    fell_back: dict[str, int] = dict.fromkeys(names, 0)
    tainted: set[tuple[int, int]] = set()  # (participant, position) of fallen-back trials
    for t in store.trials():
        if t.status != "complete" or t.summary is None:
            errors += t.error is not None
            continue
        if fell_back_summary(json.loads(t.summary)):
            fell_back[t.condition] = fell_back.get(t.condition, 0) + 1
            tainted.add((t.participant_id, t.position))
            continue  # never counted under the name of the method that fell back
        trials.append(
            _Trial(
                participant=people[t.participant_id].number,
                condition=t.condition,
                task=t.task,
                success=bool(t.success),
                completed_pct=100.0 * (t.steps_completed or 0) / max(1, t.steps_total or 1),
                human_pct=100.0 * (t.human_share or 0.0),
            )
        )
    likert: dict[str, dict[str, dict[int, int]]] = defaultdict(lambda: defaultdict(dict))
    preferred: dict[str, int] = dict.fromkeys(names, 0)
    tainted_people = {pid for pid, _ in tainted}
    for answer in store.answers():
        number = people[answer.participant_id].number
        if (answer.participant_id, answer.position) in tainted or (
            answer.position == 0 and answer.participant_id in tainted_people
        ):
            continue  # a rating (or a choice) of a robot that was not its condition
        if answer.item == "preference" and answer.condition is not None:
            preferred[answer.condition] += 1
        elif answer.value is not None and answer.condition is not None:
            likert[answer.item][answer.condition][number] = answer.value
    by_condition = {n: [t for t in trials if t.condition == n] for n in names}
    conditions: dict[str, Any] = {}
    voters = sum(preferred.values())
    for n in names:
        ts = by_condition[n]
        conditions[n] = {
            "trials": len(ts),
            "trials_fell_back": fell_back[n],
            "success_pct": _pct([t.success for t in ts]),
            "success_by_task": {
                task: _pct([t.success for t in ts if t.task == task]) for task in design.tasks
            },
            "steps_completed_pct": _mean_sd([t.completed_pct for t in ts]),
            "human_share_pct": _mean_sd([t.human_pct for t in ts]),
            "preferred_pct": 100.0 * preferred[n] / voters if voters else None,
            "likert": {
                q.id: _mean_sd([float(v) for v in likert[q.id][n].values()])
                for q in design.questionnaire
            },
        }
    tests: list[dict[str, Any]] = []
    for other in names[1:]:
        a, b = by_condition[ref], by_condition[other]
        tests.append(_fisher(ref, other, a, b))
        for metric, field in (
            ("steps_completed_pct", "completed_pct"),
            ("human_share_pct", "human_pct"),
        ):
            pairs = _pairs(
                {t.participant: getattr(t, field) for t in a},
                {t.participant: getattr(t, field) for t in b},
            )
            tests.append(_wilcoxon(metric, ref, other, pairs))
        for q in design.questionnaire:
            pairs = _pairs(
                {k: float(v) for k, v in likert[q.id][ref].items()},
                {k: float(v) for k, v in likert[q.id][other].items()},
            )
            tests.append(_wilcoxon(f"likert:{q.id}", ref, other, pairs))
    if voters and len(names) == 2:
        result = stats.binomtest(preferred[ref], voters, 0.5)
        tests.append(
            {
                "metric": "preference",
                "reference": ref,
                "other": names[1],
                "test": "binomial (two-sided, against 50%)",
                "n": voters,
                "statistic": preferred[ref],
                "p_value": float(result.pvalue),
            }
        )
    complete = sum(p.stage == "done" and p.status == "complete" for p in people.values())
    return {
        "design": {"name": row.name, "version": row.version, "sha256": row.sha256},
        "recorded_with": row.code_version,
        "participants": {
            "enrolled": len(people),
            "complete": complete,
            "incomplete": sum(p.stage != "done" for p in people.values()),
            "declined": sum(p.status == "declined" for p in people.values()),
            "simulated": sum(p.simulated for p in people.values()),
        },
        "trials_counted": len(trials),
        "trials_failed": errors,
        "reference": ref,
        "conditions": conditions,
        "questionnaire": [{"id": q.id, "text": q.text} for q in design.questionnaire],
        "tests": tests,
    }


def fell_back_summary(summary: dict[str, Any]) -> bool:
    """Whether a trial's language model failed and a part fell back to the offline engine
    (such a trial is excluded from its condition and counted apart)."""
    return bool(summary.get("llm_fallbacks")) or bool(summary.get("llm_failures"))


def _pct(values: list[bool]) -> float | None:
    return 100.0 * sum(values) / len(values) if values else None


def _mean_sd(values: list[float]) -> dict[str, float | int | None]:
    if not values:
        return {"n": 0, "mean": None, "sd": None}
    sd = float(np.std(values, ddof=1)) if len(values) > 1 else None
    return {"n": len(values), "mean": float(np.mean(values)), "sd": sd}


def _pairs(a: dict[int, float], b: dict[int, float]) -> list[tuple[float, float]]:
    return [(a[k], b[k]) for k in sorted(a.keys() & b.keys())]


def _fisher(ref: str, other: str, a: list[_Trial], b: list[_Trial]) -> dict[str, Any]:
    out: dict[str, Any] = {
        "metric": "success",
        "reference": ref,
        "other": other,
        "test": "Fisher's exact (two-sided)",
        "n": len(a) + len(b),
    }
    if not a or not b:
        return {**out, "statistic": None, "p_value": None, "note": "no finished trials"}
    sa, sb = sum(t.success for t in a), sum(t.success for t in b)
    table = [[sa, len(a) - sa], [sb, len(b) - sb]]
    result = stats.fisher_exact(table)
    odds = float(result.statistic)
    return {
        **out,
        "table": table,
        "statistic": odds if math.isfinite(odds) else None,
        "p_value": float(result.pvalue),
    }


def _wilcoxon(
    metric: str, ref: str, other: str, pairs: list[tuple[float, float]]
) -> dict[str, Any]:
    out: dict[str, Any] = {
        "metric": metric,
        "reference": ref,
        "other": other,
        "test": "Wilcoxon signed-rank (two-sided, paired by participant)",
        "n": len(pairs),
    }
    diffs = [x - y for x, y in pairs]
    if not pairs:
        return {**out, "statistic": None, "p_value": None, "note": "no participant has both"}
    if all(d == 0 for d in diffs):
        return {**out, "statistic": 0.0, "p_value": 1.0, "note": "every pair is equal"}
    result = stats.wilcoxon([x for x, _ in pairs], [y for _, y in pairs])
    return {**out, "statistic": float(result.statistic), "p_value": float(result.pvalue)}


def plot_likert(report: dict[str, Any], path: Path) -> None:
    """Fig. 6: each Likert item's mean (bars) and standard deviation (whiskers) per condition."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    items = [q["id"] for q in report["questionnaire"]]
    names = list(report["conditions"])
    width = 0.8 / len(names)
    fig, ax = plt.subplots(figsize=(1.8 + 1.6 * len(items), 3.6))
    for k, name in enumerate(names):
        cells = [report["conditions"][name]["likert"][i] for i in items]
        means = [c["mean"] or 0.0 for c in cells]
        sds = [c["sd"] or 0.0 for c in cells]
        xs = [i + (k - (len(names) - 1) / 2) * width for i in range(len(items))]
        ax.bar(xs, means, width, yerr=sds, capsize=3, label=name)
    ax.set_xticks(range(len(items)), [i.replace("_", " ") for i in items])
    ax.set_ylim(0, 5.5)
    ax.set_ylabel("rating (1-5)")
    n = report["participants"]["complete"]
    ax.set_title(f"Likert ratings ({report['design']['name']}, n = {n} participants)")
    ax.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def to_json(report: dict[str, Any]) -> str:
    return json.dumps(report, indent=2, sort_keys=False)
