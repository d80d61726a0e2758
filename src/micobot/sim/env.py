"""A Gymnasium environment of the collaboration, from the robot's point of view (the paper's MDP).

Description:
    The robot and a simulated human share a task (a built-in name or a task file). Each
    step the robot does the next plan step or says a verbal primitive; within the same
    step the human answers and may act. See :mod:`micobot.sim.collaboration`.

Observation (``Dict``):
    ``locations``: for each object, the index of what it rests on (furniture, then
    objects, in task-file order); ``flags``: the boolean states (``open``, ``folded`` ...);
    ``done``: per low-level step 0 (to do), 1 (robot) or 2 (human); ``agents``: the sites
    of the robot and the human; ``image``: the apartment, ``H x W x 3`` uint8;
    ``utterance``: the human's latest words ("" for silence).

Action (``Dict``):
    ``type``: a :class:`~micobot.interaction.Move` by its position: 0 do the next step,
    1 ask for help, 2 propose a split, 3 explain an incapability, 4 accept and 5 reject the
    human's request, 6 wait, 7 confirm what the person meant, 8 answer a question;
    ``human_steps`` and ``robot_steps``: which low-level steps a
    verbal move concerns; ``text``: the words.

Reward: 1 when every step is done (sparse), else 0.

Termination: the paper's four conditions; truncation after 4T steps.

Registered for every built-in task when this module is imported (and by :mod:`micobot.sim`
when Gymnasium is imported before it; see :mod:`micobot.sim.registry`), as
``micobot/PourPackage-v1`` and so on (:data:`ENV_IDS`, from the task's name).
"""

from __future__ import annotations

import string
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from micobot.agent import Agent
from micobot.interaction import Move, Observation, RobotAction, SimulatedHuman, Termination
from micobot.sim.collaboration import Collaboration
from micobot.sim.humans import HumanProfile, OfflineHuman
from micobot.sim.layout import layout_task
from micobot.sim.registry import ENV_IDS, env_id, register_envs
from micobot.sim.render import Renderer
from micobot.skills import SetFlag
from micobot.task import Furniture, Task, TaskObject
from micobot.taskfile import load_task

__all__ = ["ENV_IDS", "CollabEnv", "env_id", "register_envs"]

CHARSET = frozenset(string.printable) - frozenset("\t\n\r\x0b\x0c")
MAX_TEXT = 400


class CollabEnv(gym.Env[dict[str, Any], dict[str, Any]]):
    """See the module docstring.

    Args:
        task: A task, a built-in name or a task-file path.
        human: The simulated human, or a profile for the offline human.
        render_mode: ``"rgb_array"`` or ``None``.
        tile_size: Pixels per grid cell in the image.
        cell_m: Metres per grid cell.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}  # noqa: RUF012 (Gymnasium's API)

    def __init__(
        self,
        task: Task | str = "pour_package",
        human: SimulatedHuman | HumanProfile | None = None,
        render_mode: str | None = None,
        tile_size: int = 8,
        cell_m: float = 0.5,
    ) -> None:
        self.task = task if isinstance(task, Task) else load_task(task)
        if human is None or isinstance(human, HumanProfile):
            human = OfflineHuman(human or HumanProfile())
        self.render_mode = render_mode
        self.layout = layout_task(self.task, cell_m)
        self.sim = Collaboration(self.task, self.layout, human)
        self.renderer = Renderer(self.sim.world, self.layout, tile_size)
        world = self.sim.world
        self.places = [f.name for f in self.task.furniture] + [o.name for o in self.task.objects]
        self.objects = [o.name for o in self.task.objects]
        self.flag_names = _flags(self.task, world)
        n = len(self.task.steps)
        image = self.renderer.frame(world.initial_state()).shape
        self.observation_space = spaces.Dict(
            {
                "locations": spaces.MultiDiscrete([len(self.places)] * len(self.objects)),
                "flags": spaces.MultiBinary(len(self.flag_names)),
                "done": spaces.MultiDiscrete([3] * n),
                "agents": spaces.MultiDiscrete([len(world.sites)] * 2),
                "image": spaces.Box(0, 255, image, np.uint8),
                "utterance": spaces.Text(MAX_TEXT, min_length=0, charset=CHARSET),
            }
        )
        self.action_space = spaces.Dict(
            {
                "type": spaces.Discrete(len(Move)),
                "human_steps": spaces.MultiBinary(n),
                "robot_steps": spaces.MultiBinary(n),
                "text": spaces.Text(MAX_TEXT, min_length=0, charset=CHARSET),
            }
        )
        self._last: Observation | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        super().reset(seed=seed)
        episode_seed = int(self.np_random.integers(2**31)) if seed is None else seed
        self._last = self.sim.reset(episode_seed)
        return self._observation(self._last), {"act": _act(self._last)}

    def step(
        self, action: dict[str, Any]
    ) -> tuple[dict[str, Any], SupportsFloat, bool, bool, dict[str, Any]]:
        move = Move.from_action(int(action["type"]))
        human = tuple(int(i) for i in np.flatnonzero(action.get("human_steps", ())))
        robot = tuple(int(i) for i in np.flatnonzero(action.get("robot_steps", ())))
        text = str(action.get("text", ""))[:MAX_TEXT]
        if move is Move.DO_NEXT:
            robot_action = RobotAction.do(self.sim.next_step)
        elif move is Move.WAIT:
            robot_action = RobotAction.wait()
        else:
            robot_action = RobotAction.say(move, text, robot_steps=robot, human_steps=human)
        self._last = self.sim.step(robot_action)
        done = self.sim.termination
        terminated = done is not None and done is not Termination.MAX_STEPS
        truncated = done is Termination.MAX_STEPS
        reward = 1.0 if done is Termination.SUCCESS else 0.0
        info: dict[str, Any] = {"act": _act(self._last), "result": self._last.last_result}
        if done is not None:
            info["termination"] = done.value
            info["summary"] = self.sim.summary()
        return self._observation(self._last), reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array" or self._last is None:
            return None
        return self.renderer.frame(self._last.state)

    def _observation(self, obs: Observation) -> dict[str, Any]:
        state = obs.state
        index = {p: i for i, p in enumerate(self.places)}
        sites = {s: i for i, s in enumerate(self.sim.world.sites)}
        utterance = obs.human_utterance.text if obs.human_utterance else ""
        return {
            "locations": np.array(
                [index[state.locations[o]] for o in self.objects], dtype=np.int64
            ),
            "flags": np.array([state.flag(e, f) for e, f in self.flag_names], dtype=np.int8),
            "done": np.array(
                [0 if a is None else 1 if a is Agent.ROBOT else 2 for a in obs.done_by],
                dtype=np.int64,
            ),
            "agents": np.array([sites[state.robot], sites[state.human]], dtype=np.int64),
            "image": self.renderer.frame(state),
            "utterance": "".join(c if c in CHARSET else "?" for c in utterance)[:MAX_TEXT],
        }


def _act(obs: Observation) -> str | None:
    return obs.human_utterance.act.value if obs.human_utterance else None


def _flags(task: Task, world: Any) -> list[tuple[str, str]]:
    """Every boolean state the task declares or its plan's skills can set, in a fixed order."""
    entities: list[Furniture | TaskObject] = [*task.furniture, *task.objects]
    found = {(e.name, name) for e in entities for name in e.states}
    for step in task.steps:
        skill = world.skill(step.primitive)
        args = skill.bind(step.primitive.args)
        for effect in skill.effects:
            if isinstance(effect, SetFlag):
                found.add((args[effect.param], effect.flag.format(**args)))
    return sorted(found)


register_envs()
