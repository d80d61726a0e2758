"""The Gymnasium environment: API conformance, determinism, pickling, rendering, reward."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

import micobot.sim
from micobot.agent import Agent
from micobot.sim.env import CollabEnv
from micobot.taskfile import builtin_tasks
from micobot.testing import check_env as check_env_contract

ALL_IDS = sorted(micobot.sim.ENV_IDS.values())


def make(env_id: str = "micobot/PourPackage-v1") -> CollabEnv:
    env = gym.make(env_id, render_mode="rgb_array").unwrapped
    assert isinstance(env, CollabEnv)
    return env


def action(env: CollabEnv, kind: int, human_steps: tuple[int, ...] = ()) -> dict[str, Any]:
    n = len(env.task.steps)
    mask = np.zeros(n, dtype=np.int8)
    for s in human_steps:
        mask[s] = 1
    return {
        "type": kind,
        "human_steps": mask,
        "robot_steps": np.zeros(n, dtype=np.int8),
        "text": "Could you please do the next step? Thank you!",
    }


def picture(env: CollabEnv) -> np.ndarray:
    image = env.render()
    assert isinstance(image, np.ndarray)
    return image


def scripted(env: CollabEnv, k: int) -> dict[str, Any]:
    """A fixed mix: do the next step twice, then ask for help on the next step."""
    nxt = env.sim.next_step
    if k % 3 == 2 or nxt in env.sim.infeasible:
        return action(env, 1, (nxt,))
    return action(env, 0)


def assert_same_obs(a: dict[str, Any], b: dict[str, Any]) -> None:
    assert set(a) == set(b)
    for key in a:
        if isinstance(a[key], np.ndarray):
            assert a[key].dtype == b[key].dtype, key
            assert np.array_equal(a[key], b[key]), key
        else:
            assert a[key] == b[key], key


def test_every_builtin_task_is_registered_under_its_own_id():
    assert set(micobot.sim.ENV_IDS) == set(builtin_tasks())
    assert micobot.sim.ENV_IDS["pack_gift_box"] == "micobot/PackGiftBox-v1"
    for name, env_id in micobot.sim.ENV_IDS.items():
        assert env_id in gym.registry
        assert make(env_id).task.name == name


@pytest.mark.parametrize("task", builtin_tasks())
def test_every_builtin_task_passes_the_environment_contract(task: str):
    check_env_contract(task)


def test_a_users_task_file_passes_the_same_environment_contract():
    check_env_contract(str(Path(__file__).parents[2] / "examples" / "tea_for_two.yaml"))


def test_the_environment_contract_catches_a_nondeterministic_env(monkeypatch):
    """The checker must be able to fail: an environment whose episodes ignore the seed."""
    real_reset = CollabEnv.reset
    draws = iter(range(1000))

    def unseeded(self, *, seed=None, options=None):
        return real_reset(self, seed=next(draws), options=options)

    monkeypatch.setattr(CollabEnv, "reset", unseeded)
    with pytest.raises(AssertionError):
        check_env_contract("pour_package", seeds=(0,))


def test_different_seeds_give_different_rollouts():
    """Determinism is not constancy: some seed changes what happens."""

    def trace(seed: int) -> list[object]:
        env = make()
        obs, _ = env.reset(seed=seed)
        out: list[object] = [obs["utterance"]]
        for k in range(12):
            obs, reward, term, trunc, info = env.step(scripted(env, k))
            out += [obs["utterance"], obs["done"].tolist(), info["result"], reward]
            if term or trunc:
                break
        return out

    traces = {repr(trace(seed)) for seed in range(6)}
    assert len(traces) > 1


def test_reset_without_a_seed_after_a_seeded_reset_is_reproducible():
    a, b = make(), make()
    a.reset(seed=11)
    b.reset(seed=11)
    obs_a, _ = a.reset()
    obs_b, _ = b.reset()
    assert_same_obs(obs_a, obs_b)


# Step 1 of these moves an object from one piece of furniture to another (pack_gift_box's
# folds a flap, which the picture does not show).
@pytest.mark.parametrize(
    "env_id", ["micobot/PourPackage-v1", "micobot/AssembleCar-v1", "micobot/ServeDinner-v1"]
)
def test_render_is_an_rgb_image_that_shows_moved_objects(env_id):
    env = make(env_id)
    env.reset(seed=0)
    before = env.render()
    assert isinstance(before, np.ndarray)
    assert before.ndim == 3
    assert before.shape[2] == 3
    assert before.dtype == np.uint8
    space = env.observation_space
    assert isinstance(space, spaces.Dict)
    assert before.shape == space["image"].shape
    state_before = env.sim.state
    # Retry the first step until the robot succeeds (every built-in's step 1 is recoverable).
    for _ in range(20):
        _, _, term, trunc, info = env.step(action(env, 0))
        assert not term
        assert not trunc
        if info["result"] == "success":
            break
    assert env.sim.done_by[0] is Agent.ROBOT
    after = env.render()
    assert isinstance(after, np.ndarray)
    assert after.shape == before.shape
    assert after.dtype == np.uint8
    assert not np.array_equal(before, after)
    moved = env.sim.state
    # The picture changes because of the objects too, not only because the robot moved.
    objects_only = moved.with_agent(Agent.ROBOT, state_before.robot).with_agent(
        Agent.HUMAN, state_before.human
    )
    assert objects_only.locations != state_before.locations
    assert not np.array_equal(env.renderer.frame(objects_only), before)
    # And the observation carries the same picture as render().
    assert np.array_equal(env._observation(env.sim.observe(None))["image"], after)


def test_a_picture_depends_only_on_the_state():
    env = make()
    env.reset(seed=0)
    renderer, start = env.renderer, env.sim.state
    first = renderer.frame(start)
    env.step(action(env, 1, (0, 1, 2)))  # the human walks and moves three objects
    moved = env.sim.state
    assert moved.human != start.human
    assert not np.array_equal(renderer.frame(moved), first)
    assert np.array_equal(renderer.frame(start), first)
    assert np.array_equal(renderer.frame(moved), renderer.frame(moved))


def test_render_without_rgb_array_mode_returns_none():
    env = gym.make("micobot/PourPackage-v1").unwrapped
    env.reset(seed=0)
    assert env.render() is None


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_observations_stay_in_the_observation_space(env_id):
    env = make(env_id)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    for k in range(4 * len(env.task.steps)):
        act = scripted(env, k)
        assert env.action_space.contains(act)
        obs, _, term, trunc, _ = env.step(act)
        assert env.observation_space.contains(obs), obs
        if term or trunc:
            break


def test_observation_reflects_who_did_each_step():
    env = make()
    env.reset(seed=1)
    obs, *_ = env.step(action(env, 1, (0, 1)))  # the default human always helps
    assert obs["done"].tolist()[:2] == [2, 2]
    assert obs["utterance"] != ""
    for _ in range(20):
        obs, _, _, _, info = env.step(action(env, 0))
        if info["result"] == "success":
            break
    assert obs["done"].tolist()[:3] == [2, 2, 1]


@pytest.mark.parametrize("seed", range(6))
def test_reward_is_one_exactly_at_success(seed):
    env = make()
    env.reset(seed=seed)
    rewards: list[float] = []
    last_info: dict[str, Any] = {}
    for k in range(4 * len(env.task.steps)):
        _, reward, term, trunc, last_info = env.step(scripted(env, k))
        assert isinstance(reward, float)
        rewards.append(reward)
        if term or trunc:
            break
    assert all(r == 0.0 for r in rewards[:-1])
    if last_info.get("termination") == "success":
        assert rewards[-1] == 1.0
        assert term
        assert not trunc
    else:
        assert rewards[-1] == 0.0


def test_reward_one_when_the_human_finishes_everything():
    env = make()
    env.reset(seed=0)
    n = len(env.task.steps)
    _, reward, term, trunc, info = env.step(action(env, 1, tuple(range(n))))
    assert reward == 1.0
    assert term is True
    assert trunc is False
    assert info["termination"] == "success"
    assert info["summary"]["success"] is True


def test_waiting_4t_steps_truncates_with_zero_reward():
    env = make()
    env.reset(seed=0)
    n = len(env.task.steps)
    for k in range(4 * n):
        _, reward, term, trunc, info = env.step(action(env, 6))
        assert reward == 0.0
        assert term is False
        assert trunc is (k == 4 * n - 1)
    assert info["termination"] == "max_steps"
