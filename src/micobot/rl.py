"""The RL baseline (paper, Appendix H): PPO training, the shipped actor, and its robot policy.

Training (the ``rl`` extra: stable-baselines3 and PyTorch) runs stable-baselines3's PPO
with an ``MlpPolicy`` on :class:`~micobot.sim.rlenv.AllocatorEnv`, against the offline
simulated person with ``p_help = 1`` (the paper could not train with ``p_help ~ U[0, 1]``).
The actor network (the policy MLP and its action head; not the value network) is then
copied out of PyTorch into numpy arrays, so that running the policy needs neither torch
nor stable-baselines3: :class:`RLPolicy` takes the deterministic action, the argmax of
each head's logits, as ``PPO.predict(deterministic=True)`` does; a test checks the two
agree.

Models are saved without pickle: the weights in ``rl.npz`` (read with
``allow_pickle=False``) and their schema in ``rl.json`` (task, observation entries,
action heads, the PPO settings, the training command, seed, library versions, the return
curve and the evaluation).
"""

from __future__ import annotations

import itertools
import json
import platform
import time
from dataclasses import asdict, dataclass, field, replace
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from micobot.errors import RLModelError
from micobot.interaction import Observation, RobotAction, TurnReport
from micobot.modelfiles import file_key, frozen, models_root, read_arrays, read_schema
from micobot.sim.collaboration import Collaboration
from micobot.sim.humans import HumanProfile, OfflineHuman
from micobot.sim.layout import layout_task
from micobot.sim.rlenv import TRAINING_PROFILE, ActionDecoder, AllocatorEnv, ObservationEncoder
from micobot.sim.runner import run_episode
from micobot.task import Task
from micobot.taskcache import BoundedCache, task_key
from micobot.taskfile import builtin_tasks, world_sha256

FORMAT = "micobot-rl/1"
WEIGHTS, SCHEMA = "rl.npz", "rl.json"
EVAL_SEED = 1_000_000  # evaluation episodes use seeds from here, apart from training's draws


@dataclass(frozen=True)
class PPOSettings:
    """The PPO hyperparameters (stable-baselines3's names); recorded in the schema."""

    n_steps: int = 512
    batch_size: int = 128
    n_epochs: int = 5
    gamma: float = 0.99
    learning_rate: float = 3e-4
    ent_coef: float = 0.01
    hidden: tuple[int, ...] = (32, 32)


@dataclass(frozen=True)
class Actor:
    """The actor network as numpy arrays: tanh hidden layers, then linear action logits.

    Attributes:
        layers: ``(weight, bias)`` per layer, ``weight`` of shape ``(inputs, outputs)``.
        heads: The action heads' sizes (the ``MultiDiscrete`` ``nvec``).
        schema: What the JSON file records.
    """

    layers: tuple[tuple[np.ndarray, np.ndarray], ...]
    heads: tuple[int, ...]
    schema: dict[str, Any] = field(default_factory=dict)

    def logits(self, x: np.ndarray) -> np.ndarray:
        """The action logits of each row of ``x`` (all heads side by side)."""
        h = np.asarray(x, dtype=np.float32)
        for w, b in self.layers[:-1]:
            h = np.tanh(h @ w + b)
        w, b = self.layers[-1]
        return np.asarray(h @ w + b)

    def act(self, x: np.ndarray) -> np.ndarray:
        """The deterministic action of each row of ``x``: the argmax of each head."""
        logits = self.logits(np.atleast_2d(x))
        bounds = np.cumsum((0, *self.heads))
        return np.stack(
            [logits[:, a:b].argmax(axis=1) for a, b in itertools.pairwise(bounds)],
            axis=1,
        )


def extract_actor(model: Any, schema: dict[str, Any]) -> Actor:
    """Copy the actor of a stable-baselines3 ``PPO`` with an ``MlpPolicy`` into numpy.

    Raises:
        RLModelError: when the policy is not the plain MLP this module runs (flattened
            observation, tanh hidden layers, a ``MultiDiscrete`` action).
    """
    import torch
    from stable_baselines3.common.torch_layers import FlattenExtractor

    policy = model.policy
    modules = list(policy.mlp_extractor.policy_net)
    linears = [m for m in modules if isinstance(m, torch.nn.Linear)]
    plain = (
        isinstance(policy.pi_features_extractor, FlattenExtractor)
        and all(isinstance(m, torch.nn.Linear | torch.nn.Tanh) for m in modules)
        and len(modules) == 2 * len(linears)
        and hasattr(policy.action_space, "nvec")
    )
    if not plain:
        raise RLModelError("only an MlpPolicy with tanh layers and a MultiDiscrete action runs")
    layers = []
    for linear in [*linears, policy.action_net]:
        w = linear.weight.detach().cpu().numpy().astype(np.float32).T
        b = linear.bias.detach().cpu().numpy().astype(np.float32)
        layers.append((w, b))
    heads = tuple(int(n) for n in policy.action_space.nvec)
    return Actor(tuple(layers), heads, schema)


def save_actor(actor: Actor, folder: Path) -> None:
    """Write ``rl.npz`` (weights, no pickle) and ``rl.json`` (schema) into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    for i, (w, b) in enumerate(actor.layers):
        arrays[f"w{i}"], arrays[f"b{i}"] = w, b
    np.savez_compressed(folder / WEIGHTS, **arrays)  # type: ignore[arg-type]
    schema = {**actor.schema, "format": FORMAT, "heads": list(actor.heads)}
    schema["layers"] = len(actor.layers)
    (folder / SCHEMA).write_text(json.dumps(schema, indent=2) + "\n", encoding="utf-8")


_ACTORS: BoundedCache[Actor] = BoundedCache(64)
"""Policies read and checked, by their files as they are now and the task's content."""


def load_actor(folder: Path, task: Task) -> Actor:
    """Read a policy saved by :func:`save_actor` and check that it fits ``task``.

    A process reads and checks a policy once for the same files and task content (every
    ``rl`` episode builds its robot; issue 19): the actor is shared, its arrays read-only.

    Raises:
        RLModelError: naming the file, when it is missing or corrupt, or was trained for
            another task or observation, saying how to retrain.
    """
    try:
        key = (file_key(folder / SCHEMA), file_key(folder / WEIGHTS), task_key(task))
    except OSError:  # not there: reading it says so, with the fix
        return _load_actor(folder, task)
    return _ACTORS.get(key, lambda: _load_actor(folder, task))


def _load_actor(folder: Path, task: Task) -> Actor:
    retrain = f"train it with `micobot train-rl --task {task.name} --out {folder}`"
    schema = read_schema(folder / SCHEMA, FORMAT, "RL policy", retrain, RLModelError)
    encoder = ObservationEncoder(task)
    heads = [int(n) for n in ActionDecoder(task).space.nvec]
    if schema.get("observation") != encoder.names() or schema.get("heads") != heads:
        raise RLModelError(
            f"{folder / SCHEMA}: trained for task '{schema.get('task')}' with another "
            f"observation or action than task '{task.name}' has; {retrain}"
        )
    if schema.get("world_sha256") != world_sha256(task):
        raise RLModelError(
            f"{folder / SCHEMA}: trained on other content than task '{task.name}' has "
            f"(world_sha256 {str(schema.get('world_sha256'))[:12]} != {world_sha256(task)[:12]}): "
            f"the rl method needs a policy trained on this task file; {retrain}, then "
            f"--rl-policy {folder}"
        )

    def build(data: dict[str, np.ndarray]) -> Actor:
        layers = tuple(
            (data[f"w{i}"].astype(np.float32), data[f"b{i}"].astype(np.float32))
            for i in range(int(schema["layers"]))
        )
        width = encoder.size
        for w, b in layers:
            if w.ndim != 2 or w.shape[0] != width or b.shape != (w.shape[1],):
                raise ValueError("the arrays' shapes do not chain")
            width = w.shape[1]
        if width != sum(heads):
            raise ValueError("the last layer does not fit the action heads")
        for w, b in layers:
            w.setflags(write=False)  # shared by every episode of this process
            b.setflags(write=False)
        return Actor(layers, tuple(heads), frozen(schema))

    return read_arrays(folder / WEIGHTS, build, "RL policy", retrain, RLModelError)


def shipped_folder(task: Task) -> Path | None:
    """The folder of the RL policy that ships with a built-in task, if any."""
    folder = models_root() / task.name
    return folder if (folder / SCHEMA).is_file() else None


def shipped_actor(task: Task) -> Actor:
    """The RL policy shipped for a built-in task.

    Raises:
        RLModelError: when none ships for ``task``, saying how to train one.
    """
    folder = shipped_folder(task)
    if folder is None:
        spec = task.name if task.name in builtin_tasks() else "TASKFILE"
        raise RLModelError(
            f"no trained RL policy ships for task '{task.name}': the rl method needs one; "
            f"train it with `micobot train-rl --task {spec} --out DIR`, then "
            "--rl-policy DIR"
        )
    return load_actor(folder, task)


class RLPolicy:
    """The trained RL baseline as a :class:`~micobot.interaction.RobotPolicy` (numpy only).

    Args:
        task: The task.
        actor: The trained actor (the one shipped with the task by default).

    Raises:
        RLModelError: when no actor is given and none ships for the task.
    """

    def __init__(self, task: Task, actor: Actor | None = None) -> None:
        self.task = task
        self.actor = actor if actor is not None else shipped_actor(task)
        self.encoder = ObservationEncoder(task)
        self.decoder = ActionDecoder(task)
        self._rng = np.random.default_rng(0)
        self._last: tuple[int, int] | None = None

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        self._rng, self._last = rng, None
        self.decoder.reset()

    def act(self, observation: Observation) -> RobotAction:
        if observation.human_utterance is not None:
            self.decoder.hear(observation.human_utterance.text)
        who, physical = (int(a) for a in self.actor.act(self.encoder(observation))[0])
        self._last = (who, physical)
        return self.decoder((who, physical), observation.next_step, self._rng)

    def report(self) -> TurnReport:
        if self._last is None:
            return TurnReport()
        who, physical = self._last
        return TurnReport(
            extra={"rl_allocator": "human" if who else "robot", "rl_physical": physical}
        )


def evaluate(
    actor: Actor, task: Task, profile: HumanProfile, episodes: int, seed: int = EVAL_SEED
) -> dict[str, float]:
    """Success rate, steps completed and human share of ``actor`` over ``episodes`` episodes."""
    sim = Collaboration(task, layout_task(task), OfflineHuman(profile))
    policy = RLPolicy(task, actor)
    summaries = [run_episode(sim, policy, seed + i).summary for i in range(episodes)]
    return {
        "episodes": episodes,
        "success": float(np.mean([s["success"] for s in summaries])),
        "steps_completed": float(np.mean([s["steps_completed"] for s in summaries])),
        "human_share": float(np.mean([s["human_share"] for s in summaries])),
        "turns": float(np.mean([s["turns"] for s in summaries])),
    }


def train(
    task: Task,
    *,
    timesteps: int,
    seed: int = 0,
    settings: PPOSettings | None = None,
    chunks: int = 10,
    eval_episodes: int = 100,
    command: str = "",
) -> tuple[Actor, Any]:
    """Train the RL baseline with PPO against the ``p_help = 1`` simulated person.

    Args:
        task: The task.
        timesteps: Environment steps of training.
        seed: Seeds PyTorch, the environment and PPO's sampling.
        settings: PPO's hyperparameters.
        chunks: How many points of the return curve to record.
        eval_episodes: Episodes of the deterministic evaluation (p_help 1 and 0).
        command: The command line, recorded in the schema.

    Returns:
        The actor (with its schema: settings, versions, curve, evaluation) and the
        stable-baselines3 model.

    Raises:
        RLModelError: when the ``rl`` extra is not installed.
    """
    try:
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.monitor import Monitor
    except ImportError as exc:
        raise RLModelError(
            f"training the RL baseline needs the rl extra ({exc}): pip install -e '.[rl]'"
        ) from None
    settings = settings or PPOSettings()
    torch.set_num_threads(1)  # a 32-unit MLP: threads cost more than they bring
    env = Monitor(AllocatorEnv(task))
    model = PPO(
        "MlpPolicy",
        env,
        n_steps=settings.n_steps,
        batch_size=settings.batch_size,
        n_epochs=settings.n_epochs,
        gamma=settings.gamma,
        learning_rate=settings.learning_rate,
        ent_coef=settings.ent_coef,
        policy_kwargs={"net_arch": {"pi": list(settings.hidden), "vf": list(settings.hidden)}},
        seed=seed,
        device="cpu",
        verbose=0,
    )
    curve = []
    started = time.perf_counter()
    step = max(1, timesteps // chunks)
    while model.num_timesteps < timesteps:
        model.learn(min(step, timesteps - model.num_timesteps), reset_num_timesteps=False)
        recent = list(model.ep_info_buffer or ())  # the last 100 episodes (Monitor's records)
        returns = [float(e["r"]) for e in recent]
        lengths = [float(e["l"]) for e in recent]
        curve.append(
            {
                "timesteps": int(model.num_timesteps),
                "mean_return": round(float(np.mean(returns)), 4) if returns else None,
                "mean_length": round(float(np.mean(lengths)), 3) if lengths else None,
            }
        )
    wall = time.perf_counter() - started
    encoder = ObservationEncoder(task)
    schema: dict[str, Any] = {
        "format": FORMAT,
        "task": task.name,
        "task_version": task.version,
        "world_sha256": world_sha256(task),
        "observation": encoder.names(),
        "action": ["who: 0 robot, 1 ask the human", "physical: k < T do step k+1, T wait"],
        "activation": "tanh",
        "algorithm": "PPO (stable-baselines3, MlpPolicy)",
        "ppo": asdict(settings),
        "human": asdict(TRAINING_PROFILE),
        "reward": "1 when every step is done, else 0",
        "command": command,
        "seed": seed,
        "timesteps": int(model.num_timesteps),
        "train_wall_s": round(wall, 1),
        "versions": {
            "stable-baselines3": metadata.version("stable-baselines3"),
            "torch": metadata.version("torch"),
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
        "return_curve": curve,
        "final_training_success": curve[-1]["mean_return"] if curve else None,
    }
    actor = extract_actor(model, schema)
    evaluation = {
        f"p_help={p:g}": evaluate(actor, task, replace(TRAINING_PROFILE, p_help=p), eval_episodes)
        for p in (1.0, 0.0)
    }
    return replace(actor, schema={**schema, "evaluation": evaluation}), model
