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
        "name switches | unanswered parts |",
        "|---|" + "---:|" * 14,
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
            _fmt(m.get("unanswered_parts"), "{:.2f}"),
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


PAPER_TASKS = ("pour_package", "assemble_car", "pack_gift_box")
"""The paper's tasks in its order (Tasks 1-3); other tasks follow, by name."""


def task_order(tasks: Sequence[str]) -> list[str]:
    """``tasks`` in the paper's order, then the rest alphabetically."""
    rank = {t: i for i, t in enumerate(PAPER_TASKS)}
    return sorted(tasks, key=lambda t: (rank.get(t, len(rank)), t))


def plot_success_vs_effort(
    summary: dict[str, dict[str, dict[str, Any]]], path: Path
) -> dict[str, list[dict[str, Any]]]:
    """Success rate against human effort, one point per method and task (the paper's Fig. 5),
    with each rate's 95% Wilson interval as an error bar, panels in the paper's task order,
    and every label placed where it covers no point and no other label.

    Returns:
        For each task, the points drawn: the methods (those that tie share one), their
        effort, success and interval, and each label's and point's box in pixels (for tests).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = task_order(list(summary))
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.8 * len(tasks), 4.2), squeeze=False)
    drawn: dict[str, list[dict[str, Any]]] = {}
    panels = []
    for ax, task in zip(axes[0], tasks, strict=True):
        points: dict[tuple[float, float], list[str]] = defaultdict(list)
        intervals: dict[tuple[float, float], tuple[float, float]] = {}
        for name, m in summary[task].items():  # methods that tie share one labelled point
            key = (round(m["human_effort_s"], 1), round(100 * m["success_rate"], 1))
            points[key].append(name)
            low, high = m.get("success_ci") or (m["success_rate"], m["success_rate"])
            intervals[key] = (100 * low, 100 * high)
        for (x, y), names in points.items():
            ours = "micobot" in names
            low, high = intervals[(x, y)]
            ax.errorbar(
                x,
                y,
                yerr=[[y - low], [high - y]],
                fmt="o",
                color="tab:red" if ours else "tab:blue",
                ecolor="tab:red" if ours else "tab:blue",
                elinewidth=1,
                capsize=3,
                alpha=0.9,
                zorder=4 if ours else 3,
            )
        ax.set_title(task, fontsize="small")
        ax.set_xlabel("human effort (s)")
        ax.set_ylim(-5, 110)
        ax.grid(alpha=0.3)
        ax.margins(x=0.18)  # room for the labels of the outermost points
        panels.append((ax, task, points, intervals))
    axes[0][0].set_ylabel("success rate (%), 95% Wilson interval")
    fig.tight_layout()  # before the labels: they are placed where the points end up
    for ax, task, points, intervals in panels:
        drawn[task] = _place_labels(fig, ax, points, intervals)
    fig.savefig(path, dpi=120)
    # the boxes after the final layout, at the figure's own dpi (savefig's draw was at 120,
    # and a text keeps the renderer it was last drawn with)
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]  # Agg's canvas has one
    for ax, task in zip(axes[0], tasks, strict=True):
        for point in drawn[task]:
            point["label_box"] = _box(point.pop("_label").get_window_extent(renderer))
            point["point_box"] = _point_box(ax, point["effort_s"], point["success"])
    plt.close(fig)
    return drawn


def _box(extent: Any) -> tuple[float, float, float, float]:
    return (float(extent.x0), float(extent.y0), float(extent.x1), float(extent.y1))


def _point_box(ax: Any, x: float, y: float, r: float = 4.0) -> tuple[float, float, float, float]:
    px, py = ax.transData.transform((x, y))
    return (float(px - r), float(py - r), float(px + r), float(py + r))


def _overlaps(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _place_labels(
    fig: Any,
    ax: Any,
    points: dict[tuple[float, float], list[str]],
    intervals: dict[tuple[float, float], tuple[float, float]],
) -> list[dict[str, Any]]:
    """Label each point at the first of a few offsets where the label covers no point and no
    label placed before it (the highest points first); the last offset when none is free."""
    offsets = [(6, 4), (6, -12), (-6, 4), (-6, -12), (6, 14), (-6, 14), (6, -22), (-6, -22)]
    renderer = fig.canvas.get_renderer()
    placed: list[tuple[float, float, float, float]] = []
    out = []
    for (x, y), names in sorted(points.items(), key=lambda kv: -kv[0][1]):
        others = [_point_box(ax, px, py) for px, py in points]
        label = " = ".join(names)
        annotation = None
        for dx, dy in offsets:
            if annotation is not None:
                annotation.remove()
            annotation = ax.annotate(
                label,
                (x, y),
                textcoords="offset points",
                xytext=(dx, dy),
                ha="left" if dx > 0 else "right",
                fontsize=7,
                zorder=5,
            )
            box = _box(annotation.get_window_extent(renderer))
            if not any(_overlaps(box, o) for o in others + placed):
                break
        assert annotation is not None
        placed.append(_box(annotation.get_window_extent(renderer)))
        low, high = intervals[(x, y)]
        out.append(
            {
                "methods": names,
                "effort_s": x,
                "success": y,
                "interval": (low, high),
                "_label": annotation,
            }
        )
    return out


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
