"""The RL baseline's training environment: API, observation, action mapping, reward, seeding."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import micobot.sim
from micobot.interaction import Move
from micobot.sim.humans import HumanProfile
from micobot.sim.rlenv import (
    HUMAN_ACTS,
    IMAGE_SHAPE,
    RESULTS,
    ActionDecoder,
    AllocatorEnv,
    downsample,
)
from micobot.taskfile import load_task

ASK = np.array([1, 0])


def part(env: AllocatorEnv, obs: np.ndarray, name: str) -> np.ndarray:
    """The slice of the observation that holds ``name`` (step, human_act, result, pixel)."""
    names = env.encoder.names()
    return obs[[i for i, n in enumerate(names) if n.startswith(name)]]


@pytest.mark.parametrize("task", ["pour_package", "assemble_car", "pack_gift_box"])
def test_passes_gymnasium_env_checker(task: str):
    env = AllocatorEnv(task)
    check_env(env, skip_render_check=True)
    n = len(env.task.steps)
    assert env.observation_space.shape == (n + len(HUMAN_ACTS) + len(RESULTS) + 8 * 16,)
    assert list(env.decoder.space.nvec) == [2, n + 1]
    assert env.action_space is env.decoder.space


def test_observation_reads_the_step_the_answer_and_the_result():
    env = AllocatorEnv("pour_package")
    obs, _ = env.reset(seed=0)
    assert part(env, obs, "step=").tolist() == [1, 0, 0, 0, 0]
    assert part(env, obs, "result=none").tolist() == [1]
    obs, *_ = env.step(ASK)  # p_help = 1: the person agrees and does step 1 at once
    assert part(env, obs, "step=").tolist() == [0, 1, 0, 0, 0]
    assert part(env, obs, "human_act=accept").tolist() == [1]
    assert part(env, obs, "result=said").tolist() == [1]
    obs, *_ = env.step(np.array([0, 3]))  # the robot tries step 4 while step 2 is due
    assert part(env, obs, "result=invalid").tolist() == [1]
    assert part(env, obs, "step=").tolist() == [0, 1, 0, 0, 0]
    assert obs.min() >= 0.0
    assert obs.max() <= 1.0


def test_the_picture_shows_the_state_and_its_cache_is_faithful():
    env = AllocatorEnv("pour_package")
    first, _ = env.reset(seed=0)
    state = env.sim.state
    fresh = downsample(env.encoder.renderer.frame(state))
    assert fresh.shape == (IMAGE_SHAPE[0] * IMAGE_SHAPE[1],)
    assert np.array_equal(env.encoder.picture(state), fresh)
    after, *_ = env.step(ASK)  # the person carried the bowl: the picture changes
    assert not np.array_equal(part(env, first, "pixel"), part(env, after, "pixel"))


def test_actions_map_to_asking_doing_a_step_or_waiting():
    task = load_task("pour_package")
    decode = ActionDecoder(task)
    rng = np.random.default_rng(0)
    ask = decode([1, 4], 2, rng)
    assert ask.move is Move.ASK
    assert ask.utterance is not None
    assert ask.utterance.human_steps == (2,)
    assert ask.utterance.act.value == "ask_for_human_help"
    assert decode([0, 4], 2, rng).step == 4
    assert decode([0, 4], 2, rng).move is Move.DO_NEXT
    assert decode([0, 5], 2, rng).move is Move.WAIT
    assert decode([1, 0], 5, rng).move is Move.WAIT  # nothing left to do


def test_reward_is_sparse_and_only_for_the_whole_task():
    env = AllocatorEnv("pour_package")
    env.reset(seed=0)
    rewards, ends = [], []
    for _ in range(5):
        _, reward, terminated, truncated, info = env.step(ASK)
        rewards.append(float(reward))
        ends.append(terminated or truncated)
    assert rewards == [0, 0, 0, 0, 1]
    assert ends == [False, False, False, False, True]
    assert info["is_success"] is True


def test_a_person_who_never_helps_gives_no_reward():
    env = AllocatorEnv("pour_package", HumanProfile(p_help=0.0))
    env.reset(seed=0)
    total, done = 0.0, False
    info: dict[str, object] = {}
    while not done:
        _, reward, terminated, truncated, info = env.step(ASK)
        total += float(reward)
        done = terminated or truncated
    assert total == 0.0
    assert info["termination"] == "max_steps"


def test_same_seed_same_episode():
    def episode(seed: int) -> list[np.ndarray]:
        env = AllocatorEnv("pour_package", HumanProfile(p_help=0.5, initiative=0.3))
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for k in range(12):
            obs, _, terminated, truncated, _ = env.step(np.array([k % 2, 0]))
            out.append(obs)
            if terminated or truncated:
                break
        return out

    a, b, c = episode(7), episode(7), episode(8)
    assert len(a) == len(b)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert len(a) != len(c) or not all(np.array_equal(x, y) for x, y in zip(a, c, strict=False))


@pytest.mark.parametrize("env_id", sorted(micobot.sim.ALLOCATOR_ENV_IDS.values()))
def test_registered_ids_make_the_allocator_env(env_id: str):
    env = gym.make(env_id).unwrapped
    assert isinstance(env, AllocatorEnv)
    name = next(k for k, v in micobot.sim.ALLOCATOR_ENV_IDS.items() if v == env_id)
    assert env.task.name == name


def test_pickle_round_trip_continues_identically():
    env = AllocatorEnv("pour_package", HumanProfile(p_help=0.5, initiative=0.3))
    env.reset(seed=5)
    env.step(ASK)
    clone = pickle.loads(pickle.dumps(env))
    for k in range(6):
        a = env.step(np.array([k % 2, 1]))
        b = clone.step(np.array([k % 2, 1]))
        assert np.array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]
        if a[2] or a[3]:
            break
