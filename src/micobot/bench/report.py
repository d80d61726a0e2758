"""Reports: the paper-style Markdown table of a sweep's metrics, and its two figures."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from micobot.bench.metrics import ALPHA


def table(task: str, methods: dict[str, dict[str, Any]]) -> str:
    """The paper-style table of one task, as Markdown."""
    settings = sorted({k for m in methods.values() for k in m["settings"]}, key=_setting_order)
    lines = [
        f"## {task}",
        "",
        "| method | metric | " + " | ".join(settings) + " | all |",
        "|---|---|" + "---:|" * (len(settings) + 1),
    ]
    for name, m in methods.items():
        for metric, label, fmt in (
            ("success_rate", "success rate", "{:.0%}"),
            ("steps_completed", "steps completed", "{:.0%}"),
            ("human_share", "steps by the human", "{:.0%}"),
            ("human_effort_s", "human effort (s)", "{:.1f}"),
        ):
            cells = [_fmt(m["settings"].get(k, {}).get(metric), fmt) for k in settings]
            lines.append(
                f"| {name} | {label} | " + " | ".join(cells) + f" | {_fmt(m[metric], fmt)} |"
            )
    lines += [
        "",
        "Against MICoBot (Fisher's exact test on success, Mann-Whitney U on the person's "
        f"effort; a p-value of {ALPHA:g} or more is a tie), with 95% Wilson intervals:",
        "",
        "| method | success | 95% interval | Fisher p | verdict | median effort (s) | "
        "Mann-Whitney p |",
        "|---|---:|---:|---:|---|---:|---:|",
    ]
    for name, m in methods.items():
        low, high = m["success_ci"]
        versus = m.get("vs_micobot")
        if versus is None:
            lines.append(
                f"| {name} | {m['success_rate']:.0%} | {low:.0%}–{high:.0%} | — | — | — | — |"
            )
            continue
        lines.append(
            f"| {name} | {m['success_rate']:.0%} | {low:.0%}–{high:.0%} | "
            f"{_p(versus['fisher_p'])} | {versus['verdict']} | "
            f"{versus['effort_median_s']:.1f} vs {versus['effort_median_micobot_s']:.1f} | "
            f"{_p(versus['effort_p'])} |"
        )
    lines += [
        "",
        "| method | success % per s of human effort | help requests | initial acceptance | "
        "after negotiation | R-initiated | H-initiated | initiative shifts | p_H MAE | "
        "p_H MAE vs acceptance so far | faults | repeated requests | most repeats in a row | "
        "name switches |",
        "|---|" + "---:|" * 13,
    ]
    for name, m in methods.items():
        cells = [
            _fmt(m["success_per_effort"], "{:.2f}"),
            _fmt(m["help_requests"], "{:.1f}"),
            _fmt(m["initial_acceptance"], "{:.0%}"),
            _fmt(m["acceptance_after_negotiation"], "{:.0%}"),
            _fmt(m["robot_initiated"], "{:.1f}"),
            _fmt(m["human_initiated"], "{:.1f}"),
            _fmt(m["initiative_shifts"], "{:.1f}"),
            _fmt(m["p_help_mae"], "{:.2f}"),
            _fmt(m["p_help_mae_running"], "{:.2f}"),
            _fmt(m["faults"], "{:.1f}"),
            _fmt(m.get("repeat_requests"), "{:.2f}"),
            _fmt(m.get("most_repeats_in_a_row"), "{:d}"),
            _fmt(m.get("name_switches"), "{:.2f}"),
        ]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def families_report(
    summaries: dict[str, dict[str, dict[str, dict[str, Any]]]], labels: dict[str, list[str]]
) -> str:
    """Every family's tables, one section a family (``# people: calibrated (calibrated@1)``)."""
    parts = []
    for family, summary in summaries.items():
        tables = "\n".join(table(t, ms) for t, ms in summary.items())
        parts.append(f"# people: {family} ({', '.join(labels.get(family, []))})\n\n{tables}")
    return "\n".join(parts)


def _p(value: float) -> str:
    return "<0.001" if value < 0.001 else f"{value:.3f}"


def _fmt(value: float | None, fmt: str) -> str:
    return "—" if value is None else fmt.format(value)


def _setting_order(name: str) -> tuple[int, float]:
    mood, p = name.split(" ")
    return (0 if mood == "positive" else 1, float(p))


def plot_success_vs_effort(summary: dict[str, dict[str, dict[str, Any]]], path: Path) -> None:
    """Success rate against human effort, one point per method and task (the paper's Fig. 5)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = list(summary)
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.5 * len(tasks), 4), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        points: dict[tuple[float, float], list[str]] = defaultdict(list)
        for name, m in summary[task].items():  # methods that tie share one labelled point
            points[(round(m["human_effort_s"], 1), round(100 * m["success_rate"], 1))].append(name)
        xs = [x for x, _ in points]
        near_x = 0.15 * ((max(xs) - min(xs)) or 1.0)
        placed: list[tuple[float, float]] = []
        for (x, y), names in sorted(points.items(), key=lambda kv: -kv[0][1]):
            ours = "micobot" in names
            ax.scatter(x, y, color="tab:red" if ours else "tab:blue", zorder=4 if ours else 3)
            # Labels of close points are stacked downwards rather than drawn over each other.
            below = sum(1 for px, py in placed if abs(px - x) < near_x and abs(py - y) < 6)
            placed.append((x, y))
            label = " = ".join(names)
            ax.annotate(
                label,
                (x, y),
                textcoords="offset points",
                xytext=(12, 3 - 9 * below) if below else (4, 3),
                fontsize=7,
                arrowprops={"arrowstyle": "-", "lw": 0.5, "color": "grey"} if below else None,
            )
        ax.set_title(task, fontsize="small")
        ax.set_xlabel("human effort (s)")
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success rate (%)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_p_help(records: Sequence[dict[str, Any]], path: Path) -> None:
    """p_H over one MICoBot episode, falls and rises marked (the paper's Fig. 7).

    The episode drawn is the MICoBot episode with the most estimates among those whose
    person's p_help is strictly between 0 and 1, so that there is something to learn.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    candidates = [r for r in records if r["method"] == "micobot" and r.get("p_help_estimates")]
    if not candidates:
        return
    middling = [r for r in candidates if 0 < r["p_help"] < 1] or candidates
    record = max(middling, key=lambda r: len(r["p_help_estimates"]))
    p = np.array(record["p_help_estimates"])
    fig, ax = plt.subplots(figsize=(6, 3))
    ax.plot(range(len(p)), p, color="tab:blue", label="p_H estimate")
    ax.axhline(record["p_help"], color="grey", linestyle="--", label="true p_help")
    down = [i for i in range(1, len(p)) if p[i] < p[i - 1] - 1e-9]
    up = [i for i in range(1, len(p)) if p[i] > p[i - 1] + 1e-9]
    ax.scatter(down, p[down], color="tab:red", label="refusal or negative remark", zorder=3)
    ax.scatter(up, p[up], color="tab:green", label="acceptance or positive remark", zorder=3)
    ax.set_xlabel("utterance")
    ax.set_ylabel("p_H")
    ax.set_ylim(0, 1)
    title = f"{record['task']}, {record['mood']} mood, p_help {record['p_help']:g}"
    ax.set_title(title, fontsize="small")
    ax.legend(fontsize="x-small")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
