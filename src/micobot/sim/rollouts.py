"""Robot skill rollouts in the simulator, the training data of the learned Q_R (Appendix C).

For every primitive of the plan, in the state the plan reaches before it, the robot starts
at a random site (where robots stand between steps in an episode) or, for half of the
samples, on a random free cell of the apartment, and attempts the primitive once, as the
episode dynamics do: it drives the shortest grid path through the primitive's places, then
succeeds with the task's declared probability. ``seconds`` is the time to success, or the
timeout on failure. The data is written as a columnar ``.npz`` with a JSON manifest.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from micobot.robotq import TrainedQR, feature_names, features, primitives_of, save, train
from micobot.sim.layout import GridLayout, layout_task
from micobot.task import Task
from micobot.world import World

DATA, MANIFEST = "rollouts.npz", "rollouts.json"


@dataclass(frozen=True)
class Rollouts:
    """Rollout samples: ``x`` features, ``seconds`` to success, ``success``, ``step`` index."""

    x: np.ndarray
    seconds: np.ndarray
    success: np.ndarray
    step: np.ndarray
    manifest: dict[str, Any]


def collect(task: Task, rollouts: int, seed: int = 0, layout: GridLayout | None = None) -> Rollouts:
    """``rollouts`` attempts of every plan step by the robot, from random start cells."""
    layout = layout or layout_task(task)
    world = World(task)
    rng = np.random.default_rng(seed)
    free = np.argwhere(layout.walkable())
    sites = list(layout.sites)
    from_site = {s: layout.steps_from(s) for s in sites}
    vocabulary = {p: i for i, p in enumerate(primitives_of(task))}
    s_per_cell = layout.cell_m / task.robot_speed_m_s
    states = world.rollout(world.initial_state(), task.steps)
    rows, seconds, success, steps = [], [], [], []
    for state, step in zip(states, task.steps, strict=True):
        route = world.route(state, step.primitive)
        along = sum(layout.cells_between(a, b) for a, b in itertools.pairwise(route))
        reach = from_site[route[0]]
        cells, xy = np.empty(rollouts), np.empty((rollouts, 2))
        for i in range(rollouts):
            if rng.random() < 0.5:
                site = sites[int(rng.integers(len(sites)))]
                cells[i] = layout.cells_between(site, route[0])
                xy[i] = world.coordinates[site]
            else:
                x, y = free[int(rng.integers(len(free)))]
                cells[i] = reach[(int(x), int(y))]
                xy[i] = layout.cell_position((int(x), int(y)))
        cells += along
        ok = rng.random(rollouts) < step.robot.success
        t = np.where(ok, cells * s_per_cell + step.robot.duration_s, task.timeout_s)
        rows.append(features(world, state, step, xy, vocabulary))
        seconds.append(t)
        success.append(ok)
        steps.append(np.full(rollouts, step.index))
    manifest = {
        "task": task.name,
        "task_version": task.version,
        "seed": seed,
        "rollouts_per_step": rollouts,
        "samples": rollouts * len(task.steps),
        "timeout_s": task.timeout_s,
        "features": feature_names(task),
    }
    return Rollouts(
        np.vstack(rows),
        np.concatenate(seconds),
        np.concatenate(success),
        np.concatenate(steps),
        manifest,
    )


def save_rollouts(data: Rollouts, folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    columns = {name: data.x[:, i] for i, name in enumerate(data.manifest["features"])}
    columns.update(seconds=data.seconds, success=data.success, step=data.step)
    np.savez(folder / DATA, **columns)  # type: ignore[arg-type]
    (folder / MANIFEST).write_text(json.dumps(data.manifest, indent=2) + "\n", encoding="utf-8")


def load_rollouts(folder: Path) -> Rollouts:
    manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    with np.load(folder / DATA, allow_pickle=False) as z:
        x = np.column_stack([z[name] for name in manifest["features"]])
        return Rollouts(x, z["seconds"], z["success"], z["step"], manifest)


@dataclass(frozen=True)
class ActionError:
    """Held-out comparison for one primitive."""

    step: int
    primitive: str
    samples: int
    empirical_s: float
    predicted_s: float

    @property
    def error_s(self) -> float:
        return abs(self.predicted_s - self.empirical_s)


def train_qr(
    task: Task,
    folder: Path,
    *,
    rollouts: int = 100,
    seed: int = 0,
    held_out: float = 0.2,
    command: str = "",
) -> tuple[TrainedQR, list[ActionError]]:
    """Collect rollouts into ``folder`` (or reuse matching ones), fit Q_R on a split, save it.

    Returns the model and, per primitive, the held-out empirical mean seconds against the
    model's mean prediction on the same samples.
    """
    data = None
    if (folder / MANIFEST).is_file():
        data = load_rollouts(folder)
        wanted = (task.name, task.version, seed, rollouts, feature_names(task))
        have = tuple(
            data.manifest.get(k)
            for k in ("task", "task_version", "seed", "rollouts_per_step", "features")
        )
        if have != wanted:
            data = None
    if data is None:
        data = collect(task, rollouts, seed)
        save_rollouts(data, folder)
    rng = np.random.default_rng(seed)
    test = rng.random(len(data.seconds)) < held_out
    model = train(
        task,
        data.x[~test],
        data.seconds[~test],
        seed=seed,
        extra_schema={"rollouts_per_step": rollouts, "held_out": held_out, "command": command},
    )
    errors = []
    predicted = model.predict_seconds(data.x[test])
    for step in task.steps:
        mask = data.step[test] == step.index
        if mask.any():
            errors.append(
                ActionError(
                    step.index,
                    str(step.primitive),
                    int(mask.sum()),
                    float(data.seconds[test][mask].mean()),
                    float(predicted[mask].mean()),
                )
            )
    model.schema["held_out_errors_s"] = {
        f"{e.step + 1} {e.primitive}": round(e.error_s, 2) for e in errors
    }
    save(model, folder)
    return model, errors
