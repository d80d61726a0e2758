"""The RL baseline's training environment: a hierarchical allocator over the collaboration.

Description:
    The paper's hierarchical RL baseline (Appendix H) as a Gymnasium environment. Each
    environment step a high-level allocator says who does the current plan step: the
    robot or the human. If the robot, a low-level robot policy picks the discrete physical
    action to take; if the human, the robot asks for help on that step with a plain
    templated request (``ask_for_human_help``). The human is a simulated person
    (:class:`~micobot.sim.humans.OfflineHuman`); the paper trained with ``p_help = 1``.

    Our simulator abstracts navigation and manipulation into a primitive's travel time and
    success draw, so the robot's physical actions are the task's plan primitives (attempt
    plan step k) and waiting. Only the next step of the plan can be done (the simulator
    refuses any other, wasting the turn); the low-level policy has to read from the image
    and the step index which primitive is due.

Observation (``Box``, float32, in [0, 1]), built by :class:`ObservationEncoder`:
    one-hot of the next plan step (``T``); one-hot of the human's latest dialog act
    (nothing, or a :class:`~micobot.dialog.acts.HumanAct`; the simulated human's act, the
    oracle understanding that :class:`~micobot.robot.AskForHelpPolicy` also uses);
    one-hot of the result of the robot's last move (none, success, failure, invalid,
    blocked, said); the apartment picture, greyscale and box-downsampled to
    :data:`IMAGE_SHAPE`.

Action (``MultiDiscrete([2, T + 1])``), read by :class:`ActionDecoder`:
    ``[who, physical]``. ``who``: 0 the robot does the current step, 1 ask the human.
    ``physical`` (read only when ``who`` is 0): ``k < T`` attempt plan step ``k``; ``T``
    wait.

Reward: 1 when every step is done (sparse: steps are done in plan order by construction),
else 0.

Termination: the collaboration's (the paper's four conditions); truncation after 4T steps.

Registered as ``micobot/PourPackageAllocator-v0`` and so on
(:data:`micobot.sim.registry.ALLOCATOR_ENV_IDS`) when this module is imported (and by
:mod:`micobot.sim` when Gymnasium is imported before it; see :mod:`micobot.sim.registry`).
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from PIL import Image

from micobot.dialog.phrasing import TemplateGeneration
from micobot.interaction import Move, Observation, RobotAction, StepResult, Termination
from micobot.sim.collaboration import Collaboration
from micobot.sim.humans import HumanProfile, OfflineHuman
from micobot.sim.layout import layout_task
from micobot.sim.registry import register_allocator_envs
from micobot.sim.render import Renderer
from micobot.task import Task
from micobot.taskcache import BoundedCache, task_key
from micobot.taskfile import load_task
from micobot.world import World, WorldState

IMAGE_SHAPE = (8, 16)
"""Rows and columns of the downsampled greyscale picture in the observation."""
TILE_SIZE = 4
"""Pixels per grid cell of the picture before downsampling."""
HUMAN_ACTS: tuple[str | None, ...] = (
    None,
    *("accept", "reject", "request_robot", "volunteer", "propose_split", "inform"),
    *("smalltalk", "other"),
)
"""The acts the shipped policies were trained on, fixed: a later act reads as ``other``."""
RESULTS: tuple[StepResult | None, ...] = (None, *StepResult)
TRAINING_PROFILE = HumanProfile(p_help=1.0, initiative=0.1)
"""The simulated person the shipped policies were trained with (the paper's p_help = 1; the
bench's default initiative)."""


class ObservationEncoder:
    """Turns a collaboration :class:`~micobot.sim.collaboration.Observation` into the policy's
    input vector (see the module docstring); the environment and the run-time policy share it.

    Args:
        task: The task.
        tile_size: Pixels per grid cell before downsampling.
    """

    def __init__(self, task: Task, tile_size: int = TILE_SIZE) -> None:
        self.task, self.tile_size = task, tile_size
        self.n_steps = len(task.steps)
        self._renderer: Renderer | None = None
        self.size = self.n_steps + len(HUMAN_ACTS) + len(RESULTS) + IMAGE_SHAPE[0] * IMAGE_SHAPE[1]
        self.space = spaces.Box(0.0, 1.0, (self.size,), np.float32)
        self._key = task_key(task)

    @property
    def renderer(self) -> Renderer:
        """The apartment's renderer, made when a picture is first drawn."""
        if self._renderer is None:
            self._renderer = Renderer(World(self.task), layout_task(self.task), self.tile_size)
        return self._renderer

    def names(self) -> list[str]:
        """A name for each entry of the vector, in order (recorded in the model's schema)."""
        rows, cols = IMAGE_SHAPE
        return (
            [f"step={i + 1}" for i in range(self.n_steps)]
            + [f"human_act={a or 'none'}" for a in HUMAN_ACTS]
            + [f"result={r or 'none'}" for r in RESULTS]
            + [f"pixel[{r},{c}]" for r in range(rows) for c in range(cols)]
        )

    def __call__(self, observation: Observation) -> np.ndarray:
        out = np.zeros(self.size, dtype=np.float32)
        if observation.next_step < self.n_steps:
            out[observation.next_step] = 1.0
        heard = observation.human_utterance
        at = self.n_steps
        act = heard.act.value if heard is not None else None
        out[at + HUMAN_ACTS.index(act if act in HUMAN_ACTS else "other")] = 1.0
        at += len(HUMAN_ACTS)
        result = observation.last_result if observation.last_result in RESULTS else None
        out[at + RESULTS.index(result)] = 1.0
        at += len(RESULTS)
        out[at:] = self.picture(observation.state)
        return out

    def picture(self, state: WorldState) -> np.ndarray:
        """The downsampled picture of ``state`` (see :func:`downsample`), read-only.

        The picture is a pure function of the symbolic state, and episodes visit only a
        handful of states: each is drawn once in a process, for every encoder of the same
        task content (drawing them once per episode made the environment about twice as
        fast; once per process saves a renderer per episode too, issue 19).
        """

        def draw() -> np.ndarray:
            picture = downsample(self.renderer.frame(state))
            picture.setflags(write=False)
            return picture

        return _PICTURES.get((self._key, self.tile_size, state), draw)


_PICTURES: BoundedCache[np.ndarray] = BoundedCache(4096)


def downsample(image: np.ndarray) -> np.ndarray:
    """An RGB picture as greyscale in [0, 1], box-filtered to :data:`IMAGE_SHAPE`, flattened."""
    rows, cols = IMAGE_SHAPE
    grey = Image.fromarray(image).convert("L").resize((cols, rows), Image.Resampling.BOX)
    return np.asarray(grey, dtype=np.float32).reshape(-1) / 255.0


class ActionDecoder:
    """Turns the policy's ``[who, physical]`` action into a :class:`RobotAction`.

    Args:
        task: The task.
    """

    def __init__(self, task: Task) -> None:
        self.task = task
        self.n_steps = len(task.steps)
        self.space = spaces.MultiDiscrete([2, self.n_steps + 1])
        self.words = TemplateGeneration(task)  # one name per thing per episode

    def reset(self) -> None:
        """Start an episode."""
        self.words.reset()

    def hear(self, text: str) -> None:
        """The person's words: a thing they name is called their way from now on."""
        self.words.naming.hear(text)

    def __call__(self, action: Any, next_step: int, rng: np.random.Generator) -> RobotAction:
        who, physical = (int(a) for a in np.asarray(action).reshape(-1)[:2])
        if next_step >= self.n_steps:
            return RobotAction.wait()
        if who == 1:
            text = self.words.line(Move.ASK, (), (next_step,), rng)
            return RobotAction.say(Move.ASK, text, human_steps=(next_step,))
        if physical < self.n_steps:
            return RobotAction.do(physical)
        return RobotAction.wait()


class AllocatorEnv(gym.Env[np.ndarray, np.ndarray]):
    """See the module docstring.

    Args:
        task: A task, or a built-in name or task-file path.
        profile: The simulated person (:data:`TRAINING_PROFILE` by default).
    """

    metadata = {"render_modes": []}  # noqa: RUF012 (Gymnasium's API)

    def __init__(self, task: Task | str = "pour_package", profile: HumanProfile | None = None):
        self.task = task if isinstance(task, Task) else load_task(task)
        self.profile = profile or TRAINING_PROFILE
        self.sim = Collaboration(self.task, layout_task(self.task), OfflineHuman(self.profile))
        self.encoder = ObservationEncoder(self.task)
        self.decoder = ActionDecoder(self.task)
        self.observation_space = self.encoder.space
        self.action_space = self.decoder.space

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        episode_seed = int(self.np_random.integers(2**31)) if seed is None else seed
        self.decoder.reset()
        return self.encoder(self.sim.reset(episode_seed)), {}

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        move = self.decoder(action, self.sim.next_step, self.np_random)
        observation = self.sim.step(move)
        done = self.sim.termination
        info: dict[str, Any] = {"result": observation.last_result}
        if done is not None:
            info["termination"] = done.value
            info["is_success"] = done is Termination.SUCCESS
        reward = 1.0 if done is Termination.SUCCESS else 0.0
        terminated = done is not None and done is not Termination.MAX_STEPS
        truncated = done is Termination.MAX_STEPS
        return self.encoder(observation), reward, terminated, truncated, info


register_allocator_envs()
