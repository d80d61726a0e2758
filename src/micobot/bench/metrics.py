"""Metrics: a sweep's episode records turned into the paper's figures, per task and method.

The task's name in the figures (``task_label``) carries its non-default alpha and person:
episodes of another variant are another row, and RECB's share is taken per variant.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np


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
        engine = r.get("engine", "offline")
        method = r["method"] if engine == "offline" else f"{r['method']}@{engine}"
        groups[(record_label(r), method)].append(r)
    out: dict[str, dict[str, dict[str, Any]]] = defaultdict(dict)
    for (task, method), unordered in sorted(groups.items()):
        # workers finish in any order: sum in key order, so that the figures are the same
        # to the last digit however the sweep ran
        rows = sorted(unordered, key=lambda r: str(r.get("key", "")))
        settings: dict[str, list[dict[str, Any]]] = defaultdict(list)
        for r in rows:
            settings[f"{r['mood']} {r['p_help']:g}"].append(r)
        out[task][method] = {
            **_metrics(rows),
            "settings": {name: _metrics(rs) for name, rs in sorted(settings.items())},
        }
    return dict(out)


def _metrics(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    s = [r["summary"] for r in rows]

    def mean(key: str) -> float | None:
        values = [x[key] for x in s if x.get(key) is not None]
        return float(np.mean(values)) if values else None

    success = float(np.mean([x["success"] for x in s]))
    effort = mean("human_effort_s") or 0.0
    errors = [abs(e - r["p_help"]) for r in rows for e in r.get("p_help_estimates", [])]
    running = [abs(e - rate) for r in rows for e, rate in r.get("p_help_vs_acceptance", [])]
    return {
        "episodes": len(rows),
        "success_rate": success,
        "success_se": float(np.sqrt(success * (1 - success) / len(rows))),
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
        "llm_calls": mean("llm_calls"),
        "llm_tokens": mean("llm_tokens"),
        "p_help_mae": float(np.mean(errors)) if errors else None,
        "p_help_mae_running": float(np.mean(running)) if running else None,
    }
