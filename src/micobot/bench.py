"""Sweeps: every method against the same simulated people, resumable, with the paper's tables.

A sweep is the cross product of tasks, methods, moods, p_help values and trials. The
simulated person of a (task, mood, p_help, trial) is the same for every method: its seed
does not depend on the method. Each finished episode is appended to ``episodes.jsonl`` at
once and keyed by (task, method, mood, p_help, trial, seed), so a rerun over the same
folder skips what is done and a killed sweep loses only the episodes in flight.
"""

from __future__ import annotations

import json
import zlib
from collections import defaultdict
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, replace
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from micobot.baselines import METHODS, NEEDS_LLM
from micobot.engines import EngineChoice, Engines
from micobot.errors import MicobotError
from micobot.llm.settings import LLMSettings
from micobot.sim.collaboration import Collaboration
from micobot.sim.humans import HumanProfile, Mood, OfflineHuman
from micobot.sim.layout import GridLayout, layout_task
from micobot.sim.runner import run_episode
from micobot.task import Task
from micobot.taskfile import load_task

EPISODES = "episodes.jsonl"


@dataclass(frozen=True)
class Job:
    """One episode of a sweep."""

    task: str
    method: str
    mood: str
    p_help: float
    trial: int
    initiative: float = 0.1
    p_c: float | None = None  # RECB: MICoBot's share of human steps on this task
    engine: str = "offline"  # EngineChoice.label(): which engine each language part uses
    alpha: float | None = None  # the human-effort factor, when not the task's own
    model: str | None = None  # the language model, for jobs that use one
    bonuses: str = "add"  # how the simulated person combines its negotiation bonuses

    @property
    def seed(self) -> int:
        """The same for every method: the person, and the world's draws, are shared."""
        return zlib.crc32(f"{self.task}|{self.mood}|{self.p_help:g}|{self.trial}".encode())

    @property
    def key(self) -> str:
        method = self.method if self.engine == "offline" else f"{self.method}@{self.engine}"
        if self.needs_llm and self.model is not None:  # another model: other episodes
            method += f"~{self.model}"
        task = self.task if self.alpha is None else f"{self.task}@alpha={self.alpha:g}"
        if self.bonuses != "add":  # another person: other episodes
            task += f"@bonuses={self.bonuses}"
        return f"{task}|{method}|{self.mood}|{self.p_help:g}|{self.trial}|{self.seed}"

    @property
    def needs_llm(self) -> bool:
        return self.method in NEEDS_LLM or self.engine != "offline"


def plan_sweep(
    tasks: Sequence[str],
    methods: Sequence[str],
    moods: Sequence[str] = ("positive", "negative"),
    p_helps: Sequence[float] = (0.0, 0.3, 0.7, 1.0),
    trials: int = 10,
    initiative: float = 0.1,
    engine: str = "offline",
    alpha: float | None = None,
    model: str | None = None,
    bonuses: str = "add",
) -> list[Job]:
    """Every job of the sweep, in a fixed order.

    Raises:
        ValueError: naming an unknown method or mood, or a p_help outside [0, 1].
    """
    for m in methods:
        if m not in METHODS:
            raise ValueError(f"unknown method '{m}': use {', '.join(METHODS)}")
    engine = EngineChoice.from_label(engine).label()
    if alpha is not None and not alpha > 0:
        raise ValueError(f"alpha must be positive, got {alpha}")
    HumanProfile(bonuses=bonuses)  # raises for anything but add or max
    for mood in moods:
        Mood(mood)
    for p in p_helps:
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"p_help must be in [0, 1], got {p}")
    return [
        Job(
            t,
            m,
            mood,
            p,
            trial,
            initiative,
            engine=engine,
            alpha=alpha,
            model=model,
            bonuses=bonuses,
        )
        for t in tasks
        for m in methods
        for mood in moods
        for p in p_helps
        for trial in range(trials)
    ]


def done_keys(folder: Path) -> set[str]:
    """The keys of the episodes already in ``folder``'s log (a torn last line is ignored)."""
    path = folder / EPISODES
    if not path.is_file():
        return set()
    keys = set()
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            keys.add(json.loads(line)["key"])
        except (json.JSONDecodeError, KeyError, TypeError):
            continue
    return keys


@cache
def _world(task: str) -> tuple[Task, GridLayout]:
    loaded = load_task(task)
    return loaded, layout_task(loaded)


@cache
def _sandbox() -> Any:
    from micobot.program.sandbox import Sandbox

    return Sandbox()  # one per process, reused by every episode it runs


@cache
def _engines(label: str, settings: LLMSettings | None) -> Engines:
    return Engines(EngineChoice.from_label(label), settings)  # one client per process


def run_job(job: Job, settings: LLMSettings | None = None) -> dict[str, Any]:
    """Play one episode; return its record. ``settings``: the language model's, for jobs
    that use one."""
    task, layout = _world(job.task)
    if job.alpha is not None:  # every method weighs the person's effort the same way
        task = task.model_copy(update={"alpha": job.alpha})
    profile = HumanProfile(
        p_help=job.p_help, mood=Mood(job.mood), initiative=job.initiative, bonuses=job.bonuses
    )
    engines = _engines(job.engine, settings if job.needs_llm else None)
    p_c = job.p_c if job.p_c is not None else 0.5
    setup = METHODS[job.method](task, profile, _sandbox(), p_c, engines)
    policy = setup.policy
    human = OfflineHuman(setup.profile, phrasing=engines.human_phrasing())
    world = Collaboration(task, layout, human, robot=setup.robot)
    meter = engines.client if job.needs_llm else None
    result = run_episode(world, policy, job.seed, meter=meter)
    planner = getattr(policy, "planner", None)
    estimates = list(getattr(getattr(planner, "estimator", None), "history", []) or [])
    against = [list(pair) for pair in getattr(planner, "against_rate", [])]
    return {
        "key": job.key,
        **asdict(job),
        "summary": result.summary,
        "p_help_estimates": estimates,
        "p_help_vs_acceptance": against,
    }


def run_sweep(
    jobs: Iterable[Job],
    folder: Path,
    *,
    workers: int = 1,
    backend: str = "local",
    on_done: Callable[[dict[str, Any]], None] | None = None,
    settings: LLMSettings | None = None,
) -> int:
    """Run the jobs not yet in ``folder``'s log, appending each record as it finishes.

    ``backend`` is ``local`` (this process, or ``workers`` processes) or ``ray`` (a Ray
    cluster, from the ``ray`` extra; ``ray.init()`` joins the one ``RAY_ADDRESS`` names,
    or starts one on this machine with ``workers`` CPUs). ``settings`` are the language
    model's, for the ``llm`` method and LLM engines; their response cache is in
    ``folder/llm-cache`` unless they name one, so a rerun is reproducible and free.

    Returns:
        How many episodes were run.
    """
    folder.mkdir(parents=True, exist_ok=True)
    if settings is not None and settings.cache_dir is None:
        settings = settings.model_copy(update={"cache_dir": folder / "llm-cache"})
    done = done_keys(folder)
    todo = [j for j in jobs if j.key not in done and j.method != "recb"]
    later = [j for j in jobs if j.key not in done and j.method == "recb"]
    path = folder / EPISODES
    torn = path.is_file() and path.stat().st_size > 0 and not path.read_bytes().endswith(b"\n")
    with path.open("a", encoding="utf-8") as log:
        if torn:  # a crash mid-line: start the next record on a line of its own
            log.write("\n")

        def keep(record: dict[str, Any]) -> None:
            log.write(json.dumps(record, separators=(",", ":")) + "\n")
            log.flush()
            if on_done is not None:
                on_done(record)

        for batch in (todo, None):
            if batch is None:  # RECB after MICoBot: it uses MICoBot's measured human share
                shares = _micobot_shares(load_records(folder))
                batch = [
                    replace(j, p_c=shares.get(_label(j.task, j.alpha, j.bonuses), 0.5))
                    for j in later
                ]
            if backend == "ray":
                for record in _on_ray(batch, workers, settings):
                    keep(record)
            elif workers <= 1:
                for job in batch:
                    keep(run_job(job, settings))
            else:
                with ProcessPoolExecutor(workers) as pool:
                    futures = [pool.submit(run_job, j, settings) for j in batch]
                    for future in as_completed(futures):
                        keep(future.result())
    return len(todo) + len(later)


def _on_ray(
    jobs: Sequence[Job], workers: int, settings: LLMSettings | None
) -> Iterator[dict[str, Any]]:
    """Run ``jobs`` as Ray tasks; yield each record as it finishes."""
    try:
        import ray
    except ImportError as exc:
        raise MicobotError("the ray backend needs the ray extra: pip install -e '.[ray]'") from exc
    if not ray.is_initialized():
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    remote = ray.remote(run_job)
    pending = [remote.remote(j, settings) for j in jobs]
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        yield ray.get(done[0])


def _label(task: str, alpha: float | None, bonuses: str) -> str:
    """The task as the tables name it, with its non-default alpha and person, if any:
    ``pour_package (alpha 1, bonuses max)``."""
    extras = [f"alpha {alpha:g}"] if alpha is not None else []
    if bonuses != "add":
        extras.append(f"bonuses {bonuses}")
    return f"{task} ({', '.join(extras)})" if extras else task


def _record_label(r: dict[str, Any]) -> str:
    return _label(r["task"], r.get("alpha"), r.get("bonuses", "add"))


def _micobot_shares(records: Iterable[dict[str, Any]]) -> dict[str, float]:
    """MICoBot's proportion of steps done by the human, per task as the tables name it
    (RECB's p_c)."""
    shares: dict[str, list[float]] = defaultdict(list)
    for r in records:
        if r["method"] == "micobot":
            shares[_record_label(r)].append(r["summary"]["human_share"])
    return {t: float(np.mean(v)) for t, v in shares.items()}


def load_records(folder: Path) -> list[dict[str, Any]]:
    path = folder / EPISODES
    records = []
    for line in path.read_text(encoding="utf-8").splitlines() if path.is_file() else []:
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return records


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
        groups[(_record_label(r), method)].append(r)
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
        "Standard errors of the overall success rate (binomial): "
        + ", ".join(f"{name} ±{m['success_se']:.0%}" for name, m in methods.items())
        + ".",
        "",
        "| method | success % per s of human effort | help requests | initial acceptance | "
        "after negotiation | R-initiated | H-initiated | initiative shifts | p_H MAE | "
        "p_H MAE vs acceptance so far | faults |",
        "|---|" + "---:|" * 10,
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
        ]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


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
