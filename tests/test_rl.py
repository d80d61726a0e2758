"""The RL baseline: PPO training, the numpy actor against SB3's, the shipped policies."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from micobot.bench import Job, run_job
from micobot.errors import RLModelError
from micobot.methods import METHODS
from micobot.rl import (
    Actor,
    PPOSettings,
    RLPolicy,
    evaluate,
    load_actor,
    save_actor,
    shipped_actor,
    shipped_folder,
    train,
)
from micobot.sim.humans import HumanProfile
from micobot.sim.rlenv import TRAINING_PROFILE, AllocatorEnv
from micobot.taskfile import load_task
from tests.clirun import micobot

PAPER_TASKS = ["pour_package", "assemble_car", "pack_gift_box"]
TINY = PPOSettings(n_steps=128, batch_size=64, n_epochs=2)


@pytest.fixture(scope="module")
def tiny() -> tuple[Actor, Any]:
    """A PPO model trained for 256 steps (the rl extra), and its extracted actor."""
    pytest.importorskip("stable_baselines3")
    return train(
        load_task("pour_package"), timesteps=256, seed=3, settings=TINY, chunks=2, eval_episodes=3
    )


def test_numpy_actor_acts_as_sb3_predict_deterministic(tiny: tuple[Actor, Any]):
    import torch

    actor, model = tiny
    obs = np.random.default_rng(0).random((300, actor.layers[0][0].shape[0]), dtype=np.float32)
    expected, _ = model.predict(obs, deterministic=True)
    assert np.array_equal(actor.act(obs), expected)
    with torch.no_grad():
        latent = model.policy.mlp_extractor.forward_actor(torch.as_tensor(obs))
        logits = model.policy.action_net(latent).numpy()
    assert np.allclose(actor.logits(obs), logits, atol=1e-5)
    # A single observation, as the run-time policy passes it.
    assert np.array_equal(actor.act(obs[0])[0], model.predict(obs[0], deterministic=True)[0])


def test_a_short_training_run_saves_a_loadable_model(tiny: tuple[Actor, Any], tmp_path: Path):
    actor, _ = tiny
    task = load_task("pour_package")
    save_actor(actor, tmp_path)
    loaded = load_actor(tmp_path, task)
    obs = np.random.default_rng(1).random((50, loaded.layers[0][0].shape[0]))
    assert np.array_equal(loaded.logits(obs), actor.logits(obs))
    schema = json.loads((tmp_path / "rl.json").read_text())
    assert schema["timesteps"] == 256
    assert schema["seed"] == 3
    assert schema["versions"]["torch"].startswith("2.13.0")
    assert len(schema["return_curve"]) == 2
    assert set(schema["evaluation"]) == {"p_help=1", "p_help=0"}
    assert (tmp_path / "rl.npz").stat().st_size < 100_000


def test_training_is_determined_by_the_seed(tiny: tuple[Actor, Any]):
    actor, _ = tiny
    task = load_task("pour_package")
    again, _ = train(task, timesteps=256, seed=3, settings=TINY, chunks=2, eval_episodes=1)
    other, _ = train(task, timesteps=256, seed=4, settings=TINY, chunks=2, eval_episodes=1)
    same = all(
        np.array_equal(w, v) for (w, _), (v, _) in zip(actor.layers, again.layers, strict=True)
    )
    assert same
    assert not np.array_equal(actor.layers[0][0], other.layers[0][0])


def _random_actor(task_name: str, seed: int) -> Actor:
    """An untrained actor of the same shape: a stand-in for a random policy."""
    shipped = shipped_actor(load_task(task_name))
    rng = np.random.default_rng(seed)
    layers = tuple(
        (rng.normal(0, 1, w.shape), rng.normal(0, 1, b.shape)) for w, b in shipped.layers
    )
    return Actor(layers, shipped.heads)


def test_shipped_policy_finishes_pour_package_with_a_helpful_person_fast():
    task = load_task("pour_package")
    trained = evaluate(shipped_actor(task), task, TRAINING_PROFILE, episodes=40)
    assert trained["success"] >= 0.95
    assert trained["turns"] <= 5.5  # one turn per step: it has learnt to ask
    # Untrained actors, and uniformly random actions, miss at least one of the two marks.
    for seed in range(3):
        untrained = evaluate(_random_actor("pour_package", seed), task, TRAINING_PROFILE, 40)
        assert untrained["success"] < 0.95 or untrained["turns"] > 5.5
    env = AllocatorEnv(task)
    env.reset(seed=0)
    env.action_space.seed(0)
    turns, episodes = 0, 0
    while episodes < 40:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        turns += 1
        if terminated or truncated:
            episodes += 1
            env.reset()
    assert turns / episodes > 5.5


def test_shipped_policy_fails_with_a_person_who_never_helps():
    """The paper's finding: trained with p_help = 1, it never learnt to cope with refusals."""
    task = load_task("pour_package")
    result = evaluate(shipped_actor(task), task, HumanProfile(p_help=0.0, initiative=0.1), 20)
    assert result["success"] <= 0.1


@pytest.mark.parametrize("name", PAPER_TASKS)
def test_policies_ship_for_the_papers_tasks_with_their_provenance(name: str):
    task = load_task(name)
    folder = shipped_folder(task)
    assert folder is not None
    actor = load_actor(folder, task)
    schema = actor.schema
    assert schema["command"].startswith(f"micobot train-rl --task {name} ")
    assert schema["human"]["p_help"] == 1.0
    assert schema["evaluation"]["p_help=1"]["success"] > 0.5
    size = (folder / "rl.npz").stat().st_size + (folder / "rl.json").stat().st_size
    assert size < 100_000


def test_same_seed_same_rl_episode():
    first = run_job(Job("pour_package", "rl", "negative", 0.7, 2))
    again = run_job(Job("pour_package", "rl", "negative", 0.7, 2))
    assert first["summary"] == again["summary"]
    assert "rl" in METHODS


def test_a_task_without_a_trained_policy_is_a_clear_error():
    task = load_task("serve_dinner")
    with pytest.raises(RLModelError, match="micobot train-rl --task serve_dinner"):
        RLPolicy(task)


def test_a_policy_for_another_task_or_a_corrupt_one_is_a_clear_error(tmp_path: Path):
    pour = shipped_folder(load_task("pour_package"))
    assert pour is not None
    with pytest.raises(RLModelError, match="another observation or action"):
        load_actor(pour, load_task("assemble_car"))
    (tmp_path / "rl.json").write_text((pour / "rl.json").read_text())
    (tmp_path / "rl.npz").write_bytes(b"not a zip file")
    with pytest.raises(RLModelError, match=r"rl\.npz: cannot read"):
        load_actor(tmp_path, load_task("pour_package"))
    with pytest.raises(RLModelError, match=r"rl\.json: cannot read"):
        load_actor(tmp_path / "missing", load_task("pour_package"))


def test_cli_bench_runs_rl_and_refuses_a_task_without_a_policy(tmp_path: Path):
    out = tmp_path / "bench"
    result = micobot(
        "bench", "-t", "pour_package", "--methods", "rl,random", "--trials", "2",
        "--person-p-help", "0,1", "--moods", "positive", "--out", str(out), "--json",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    assert payload["episodes"] == 8
    assert set(payload["people"]["calibrated"]["methods"]) == {"rl", "random"}
    missing = micobot("bench", "-t", "serve_dinner", "--methods", "rl", "--out", str(out))
    assert missing.returncode == 2
    assert "train-rl --task serve_dinner" in missing.stderr


def test_cli_run_method_rl():
    result = micobot("run", "--method", "rl", "--person-p-help", "1", "--seed", "1", "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["success"] is True


def test_cli_train_rl_writes_a_model(tmp_path: Path):
    pytest.importorskip("stable_baselines3")
    result = micobot(
        "train-rl", "--task", "pour_package", "--timesteps", "512", "--out", str(tmp_path)
    )
    assert result.returncode == 0, result.stderr
    assert "deterministic, p_help=1" in result.stdout
    actor = load_actor(tmp_path, load_task("pour_package"))
    assert actor.schema["command"] == (
        f"micobot train-rl --task pour_package --timesteps 512 --seed 0 --out {tmp_path}"
    )
