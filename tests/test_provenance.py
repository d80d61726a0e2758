"""A sweep knows what it measured: its manifest, keys that change with what made the
episodes, trained models bound to their task's content, and the flags for a user's own."""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import pytest

from micobot.qfunctions import PriorRobotQ
from micobot.robotq import LearnedRobotQ, ModelMismatch, robot_q
from micobot.taskfile import builtin_task_text, parse_task, task_sha256, world_sha256
from micobot.world import World
from tests.clirun import micobot

ORIGINAL = builtin_task_text("pour_package")
BENCH = ["bench", "--methods", "micobot", "--trials", "2", "--moods", "positive"]
BENCH += ["--p-help", "0.7", "--json"]


def _bench(task: Path, out: Path) -> dict[str, Any]:
    result = micobot(*BENCH, "--task", str(task), "--out", str(out))
    assert result.returncode == 0, result.stderr
    data: dict[str, Any] = json.loads(result.stdout)
    return data


def test_editing_the_task_file_reruns_and_never_mixes_in_the_old_episodes(tmp_path: Path):
    task, out = tmp_path / "pour.yaml", tmp_path / "b"
    task.write_text(ORIGINAL)
    first = _bench(task, out)
    assert first["episodes_run"] == 2
    assert _bench(task, out)["episodes_run"] == 0  # the same content: resumed
    task.write_text(ORIGINAL.replace("version: 1", "version: 2"))
    bumped = _bench(task, out)
    assert bumped["episodes_run"] == 2  # before: 0, and the old figures reported
    assert bumped["episodes"] == 2  # the old records are not counted with the new
    task.write_text(ORIGINAL.replace("human_s: 12.0", "human_s: 40.0"))
    assert _bench(task, out)["episodes_run"] == 2


def test_the_manifest_records_what_each_run_measured(tmp_path: Path):
    task, out = tmp_path / "pour.yaml", tmp_path / "b"
    task.write_text(ORIGINAL)
    _bench(task, out)
    _bench(task, out)
    runs = json.loads((out / "manifest.json").read_text())["runs"]
    assert len(runs) == 2
    run = runs[0]
    assert run["command"][:2] == ["micobot", "bench"]
    assert run["settings"]["methods"] == ["micobot"]
    assert run["tasks"] == {str(task): task_sha256(parse_task(ORIGINAL))}
    assert run["people"]["calibrated"]["person"].startswith("calibrated@")
    assert len(run["people"]["calibrated"]["sha256"]) == 64
    assert run["engines"] == ["offline"]
    assert run["micobot"]
    assert run["date"].endswith("+00:00")
    assert "git_commit" in run


def test_an_edited_copy_of_a_built_in_task_does_not_use_its_trained_q_r():
    same = parse_task(ORIGINAL)
    assert isinstance(robot_q(World(same)), LearnedRobotQ)  # the shipped model fits
    longer = parse_task(ORIGINAL.replace("human_s: 12.0", "human_s: 40.0"))
    assert longer.name == same.name
    assert world_sha256(longer) != world_sha256(same)
    with pytest.warns(ModelMismatch, match="using the prior Q_R"):
        q = robot_q(World(longer))
    assert isinstance(q, PriorRobotQ)


def test_an_alpha_or_version_change_keeps_the_trained_model():
    variant = parse_task(
        ORIGINAL.replace("alpha: 10.0", "alpha: 1.0").replace("version: 1", "version: 3")
    )
    assert task_sha256(variant) != task_sha256(parse_task(ORIGINAL))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert isinstance(robot_q(World(variant)), LearnedRobotQ)


def test_rl_policy_and_qr_flags_take_a_users_own_models(tmp_path: Path):
    models = Path(__file__).parents[1] / "src" / "micobot" / "models"
    ok = micobot("run", "--method", "rl", "--rl-policy", str(models / "pour_package"), "--json")
    assert ok.returncode == 0, ok.stderr
    wrong = micobot("run", "--method", "rl", "--rl-policy", str(models / "assemble_car"))
    assert wrong.returncode == 2
    assert "micobot train-rl --task pour_package" in wrong.stderr
    own = tmp_path / "mine.yaml"
    own.write_text(ORIGINAL.replace("name: pour_package", "name: my_pour"))
    rl = micobot(*BENCH, "--methods", "rl", "--task", str(own), "--out", str(tmp_path / "b"))
    assert rl.returncode == 2
    assert "the rl method needs one" in rl.stderr
    assert "--rl-policy DIR" in rl.stderr
    qr = micobot(*BENCH, "--task", "pour_package", "--qr", "prior", "--out", str(tmp_path / "q"))
    assert qr.returncode == 0, qr.stderr
    records = [json.loads(line) for line in (tmp_path / "q" / "episodes.jsonl").open()]
    assert {r["qr"] for r in records} == {"prior"}


def test_the_resume_key_changes_with_every_input():
    from dataclasses import replace

    from micobot.bench.sweep import plan_sweep

    job = plan_sweep(["pour_package"], ["micobot"], ["positive"], [0.7], 1)[0]
    changed = [
        replace(job, task_sha256="0" * 64),
        replace(job, person_sha256="0" * 64),
        replace(job, person="calibrated@99"),
        replace(job, code="0.0.0"),
        replace(job, qr="prior"),
        replace(job, models_sha256="1" * 64),
    ]
    assert len({job.key, *(j.key for j in changed)}) == 1 + len(changed)


def test_how_a_thing_is_spoken_does_not_change_the_world_a_model_learned():
    """``plural:`` is grammar for the robot's words; the Q_R it was trained with still fits."""
    same = parse_task(ORIGINAL)
    spoken = parse_task(ORIGINAL.replace("{name: scissors,", "{name: scissors, plural: true,", 1))
    scissors = spoken.object_named("scissors")
    assert scissors is not None
    assert scissors.plural is True
    assert task_sha256(spoken) != task_sha256(same)  # another task for a sweep's key
    assert world_sha256(spoken) == world_sha256(same)
    assert isinstance(robot_q(World(spoken)), LearnedRobotQ)
