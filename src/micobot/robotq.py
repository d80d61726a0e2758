"""The robot's Q-function learned from simulated skill rollouts (paper, Appendix C).

Samples ``(o, a, T)`` are the symbolic observation, the action (a plan primitive) and the
seconds until the robot succeeded, or the timeout when it failed. The model is the paper's:
one hidden layer of 32 units (scikit-learn's ``MLPRegressor``: Adam, squared loss), here
on standardised features and standardised targets ``-T``.

Features (:func:`feature_names`): the robot's position in metres, the positions of the
first and last places the primitive visits, and a one-hot code of the primitive among the
task's.

Feasibility: a step is infeasible for the robot (a hard "not R" constraint) when the
predicted expected seconds, with the robot already where the step starts, reach
``infeasible_fraction`` (0.95) of the timeout. Expected seconds are
``p * attempt + (1 - p) * timeout``, so this means a success probability of at most
about 10% for the paper's skills. A step that always failed in the rollouts is predicted
at the timeout.

Models are saved without pickle: the weights in a ``.npz`` read with ``allow_pickle=False``,
and their schema in a JSON file (task, features, primitives, timeout, training command).
"""

from __future__ import annotations

import hashlib
import json
import warnings
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, cast

import numpy as np

from micobot.errors import RobotQError
from micobot.modelfiles import file_key, frozen, models_root, read_arrays, read_schema
from micobot.qfunctions import PriorRobotQ, QFunction
from micobot.task import Step, Task
from micobot.taskcache import BoundedCache, world_key, world_sha256_of
from micobot.taskfile import world_sha256
from micobot.world import World, WorldState

FORMAT = "micobot-qr/1"
WEIGHTS, SCHEMA = "qr.npz", "qr.json"


def primitives_of(task: Task) -> list[str]:
    """The task's distinct primitives, in plan order (the action vocabulary)."""
    return list(dict.fromkeys(str(s.primitive) for s in task.steps))


def feature_names(task: Task) -> list[str]:
    base = ["robot_x", "robot_y", "start_x", "start_y", "end_x", "end_y"]
    return base + [f"action={p}" for p in primitives_of(task)]


def features(
    world: World, state: WorldState, step: Step, robot_xy: np.ndarray, vocabulary: dict[str, int]
) -> np.ndarray:
    """Feature rows for ``step`` in ``state`` with the robot at each row of ``robot_xy``."""
    route = world.route(state, step.primitive)
    start, end = world.coordinates[route[0]], world.coordinates[route[-1]]
    n = len(robot_xy)
    out = np.zeros((n, 6 + len(vocabulary)))
    out[:, 0:2] = robot_xy
    out[:, 2:4] = start
    out[:, 4:6] = end
    out[:, 6 + vocabulary[str(step.primitive)]] = 1.0
    return out


@dataclass(frozen=True)
class TrainedQR:
    """A fitted model: the scaler's and the network's arrays, and the schema.

    Prediction is the network's forward pass on these arrays (ReLU hidden layer, linear
    output), the computation of ``MLPRegressor.predict``; a test checks the two agree.
    Keeping it in numpy spares the planner scikit-learn's import and per-call overhead.
    """

    mean: np.ndarray
    scale: np.ndarray
    w0: np.ndarray
    b0: np.ndarray
    w1: np.ndarray
    b1: np.ndarray
    target_mean: float
    target_scale: float
    schema: dict[str, Any]
    network: Any = None  # the scikit-learn estimator, when trained in this process

    @cached_property
    def digest(self) -> str:
        """The SHA-256 of the arrays and the schema: what the predictions are a function of
        (the planner's shared Q tables are keyed by it)."""
        h = hashlib.sha256(json.dumps(self.schema, sort_keys=True, default=str).encode())
        for a in (self.mean, self.scale, self.w0, self.b0, self.w1, self.b1):
            h.update(np.ascontiguousarray(a, dtype=float).tobytes())
        h.update(np.array([self.target_mean, self.target_scale], dtype=float).tobytes())
        return h.hexdigest()

    def predict_seconds(self, x: np.ndarray) -> np.ndarray:
        """Expected seconds to success (``-Q``), clipped to [0, timeout]."""
        hidden = np.maximum((x - self.mean) / self.scale @ self.w0 + self.b0, 0.0)
        q = (hidden @ self.w1 + self.b1)[:, 0] * self.target_scale + self.target_mean
        return np.asarray(np.clip(-q, 0.0, float(self.schema["timeout_s"])), dtype=float)


def train(
    task: Task,
    x: np.ndarray,
    seconds: np.ndarray,
    *,
    seed: int = 0,
    max_iter: int = 3000,
    extra_schema: dict[str, Any] | None = None,
) -> TrainedQR:
    """Fit Q_R on rollout features ``x`` and seconds-to-success ``seconds`` (targets ``-T``)."""
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neural_network import MLPRegressor
    from sklearn.preprocessing import StandardScaler

    scaler = StandardScaler().fit(x)
    target = -np.asarray(seconds, dtype=float)
    mean, scale = float(target.mean()), float(target.std() or 1.0)
    network = MLPRegressor(
        hidden_layer_sizes=(32,),
        activation="relu",
        solver="adam",
        alpha=1e-4,
        learning_rate_init=1e-3,
        max_iter=max_iter,
        tol=1e-6,
        n_iter_no_change=50,
        random_state=seed,
    )
    with warnings.catch_warnings(record=True) as caught:
        # Noisy targets (a success or the timeout) keep Adam from "converging"; the
        # held-out errors, not the warning, say whether the fit is good enough. The warning
        # is kept in the schema (``converged``), for `micobot train-qr` to report.
        warnings.simplefilter("always", ConvergenceWarning)
        network.fit(scaler.transform(x), (target - mean) / scale)
    unconverged = [w for w in caught if issubclass(w.category, ConvergenceWarning)]
    schema = {
        "format": FORMAT,
        "task": task.name,
        "task_version": task.version,
        "world_sha256": world_sha256(task),
        "features": feature_names(task),
        "primitives": primitives_of(task),
        "timeout_s": task.timeout_s,
        "infeasible_fraction": 0.95,
        "seed": seed,
        "iterations": int(network.n_iter_),
        "converged": not unconverged,
        **(extra_schema or {}),
    }
    return TrainedQR(
        np.asarray(scaler.mean_, dtype=float),
        np.asarray(scaler.scale_, dtype=float),
        np.asarray(network.coefs_[0], dtype=float),
        np.asarray(network.intercepts_[0], dtype=float),
        np.asarray(network.coefs_[1], dtype=float),
        np.asarray(network.intercepts_[1], dtype=float),
        mean,
        scale,
        schema,
        network,
    )


def save(model: TrainedQR, folder: Path) -> None:
    """Write ``qr.npz`` (weights, no pickle) and ``qr.json`` (schema) into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    np.savez(
        folder / WEIGHTS,
        scaler_mean=model.mean,
        scaler_scale=model.scale,
        w0=model.w0,
        w1=model.w1,
        b0=model.b0,
        b1=model.b1,
        target=np.array([model.target_mean, model.target_scale]),
    )
    (folder / SCHEMA).write_text(json.dumps(model.schema, indent=2) + "\n", encoding="utf-8")


_MODELS: BoundedCache[TrainedQR] = BoundedCache(64)
"""Models read and checked, by their files as they are now and the features asked for."""


def load(folder: Path, task: Task) -> TrainedQR:
    """Read a model saved by :func:`save` and check that it fits ``task``.

    A process reads and checks a model once for the same files and features (every
    episode builds its robot; issue 19): the model is shared, so nothing may change it.

    Raises:
        RobotQError: naming the file, when it is missing or corrupt, or was trained on a
            different feature set, saying how to retrain.
    """
    try:
        key = (file_key(folder / SCHEMA), file_key(folder / WEIGHTS), *feature_names(task))
    except OSError:  # not there: reading it says so, with the fix
        return _load(folder, task)
    return _MODELS.get(key, lambda: _load(folder, task))


def _load(folder: Path, task: Task) -> TrainedQR:
    retrain = f"retrain it with `micobot train-qr --task {task.name} --out {folder}`"
    schema = read_schema(folder / SCHEMA, FORMAT, "Q_R model", retrain, RobotQError)
    expected = feature_names(task)
    if schema.get("features") != expected:
        have = schema.get("features")
        missing = [f for f in expected if f not in (have or [])]
        extra = [f for f in (have or []) if f not in expected]
        raise RobotQError(
            f"{folder / SCHEMA}: trained for task '{schema.get('task')}' on other features than "
            f"task '{task.name}' has (missing {missing[:3]}, unexpected {extra[:3]}); {retrain}"
        )

    def build(arrays: dict[str, np.ndarray]) -> TrainedQR:
        a = {k: v.astype(float) for k, v in arrays.items()}
        n, hidden = a["w0"].shape
        shapes_ok = (
            n == len(expected)
            and a["scaler_mean"].shape == a["scaler_scale"].shape == (n,)
            and a["b0"].shape == (hidden,)
            and a["w1"].shape == (hidden, 1)
            and a["b1"].shape == (1,)
            and a["target"].shape == (2,)
        )
        if not shapes_ok:
            raise ValueError("the arrays' shapes do not fit the features")
        for value in a.values():
            value.setflags(write=False)  # shared by every episode of this process
        return TrainedQR(
            a["scaler_mean"],
            a["scaler_scale"],
            a["w0"],
            a["b0"],
            a["w1"],
            a["b1"],
            float(a["target"][0]),
            float(a["target"][1]),
            frozen(schema),
        )

    return read_arrays(folder / WEIGHTS, build, "Q_R model", retrain, RobotQError)


class LearnedRobotQ:
    """A :class:`~micobot.qfunctions.QFunction` for the robot from a trained model.

    Args:
        world: The task's forward model.
        model: A model trained for this task (see :func:`load`).
    """

    def __init__(self, world: World, model: TrainedQR) -> None:
        self.world, self.model = world, model
        self.vocabulary = {p: i for i, p in enumerate(model.schema["primitives"])}
        self.threshold = float(model.schema["infeasible_fraction"]) * float(
            model.schema["timeout_s"]
        )
        task = world_key(world)
        self.cache_key: Hashable | None = (
            None if task is None else cast(Hashable, (type(self), task, model.digest))
        )

    def values(self, state: WorldState, step: Step, sites: Sequence[str]) -> np.ndarray:
        xy = np.array([self.world.coordinates[s] for s in sites], dtype=float)
        return -self.model.predict_seconds(features(self.world, state, step, xy, self.vocabulary))

    def feasible(self, state: WorldState, step: Step) -> bool:
        if step.robot.success == 0.0:  # the task says the robot cannot: never overruled
            return False
        start = self.world.route(state, step.primitive)[0]
        return bool(-self.values(state, step, [start])[0] < self.threshold)


def shipped_model_folder(task: Task) -> Path | None:
    """The folder of the model that ships with a built-in task, if any."""
    folder = models_root() / task.name
    return folder if (folder / SCHEMA).is_file() else None


def robot_q(world: World, spec: str = "default") -> QFunction:
    """The robot's Q-function by name: ``default`` (the model shipped with a built-in task,
    else the prior), ``prior`` (the capability table) or the folder of a trained model.

    Raises:
        RobotQError: when the folder holds no usable model for this task.
    """
    if spec == "prior":
        return PriorRobotQ(world)
    folder = shipped_model_folder(world.task) if spec == "default" else Path(spec)
    if folder is None:
        return PriorRobotQ(world)
    model = load(folder, world.task)
    trained_on = model.schema.get("world_sha256")
    if trained_on != world_sha256_of(world.task):
        # same name and steps, other content (an edited copy of a built-in task, say):
        # the model learned other rooms or durations, so the prior is the honest choice
        warnings.warn(
            f"{folder / SCHEMA}: trained on other content than task '{world.task.name}' "
            f"has (world_sha256 {str(trained_on)[:12]} != {world_sha256(world.task)[:12]}); "
            f"using the prior Q_R. Train one: micobot train-qr --task TASKFILE --out DIR, "
            "then --qr DIR",
            ModelMismatch,
            stacklevel=2,
        )
        return PriorRobotQ(world)
    return LearnedRobotQ(world, model)


class ModelMismatch(UserWarning):
    """A trained model was made for other task content than the task it is asked for."""
