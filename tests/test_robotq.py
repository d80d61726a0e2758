"""The learned Q_R: rollouts, training, safe saving, feasibility, and its use by the planner."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from micobot.errors import RobotQError
from micobot.qfunctions import PriorRobotQ
from micobot.robotq import LearnedRobotQ, load, robot_q, save, shipped_model_folder, train
from micobot.sim.rollouts import collect, load_rollouts, save_rollouts, train_qr
from micobot.taskfile import builtin_tasks, load_task
from micobot.world import World
from tests.clirun import micobot


def test_rollouts_time_successes_and_charge_the_timeout_for_failures(tmp_path: Path):
    task = load_task("pour_package")
    data = collect(task, 40, seed=3)
    assert data.x.shape == (40 * 5, len(data.manifest["features"]))
    assert np.all(data.seconds[~data.success] == task.timeout_s)
    assert np.all(data.seconds[data.success] < task.timeout_s)
    assert not data.success[data.step == 3].any()  # step 4: the robot cannot open the package
    rate = data.success[data.step == 0].mean()
    assert 0.75 <= rate <= 1.0  # declared 0.9
    save_rollouts(data, tmp_path)
    again = load_rollouts(tmp_path)
    assert np.array_equal(again.x, data.x)
    assert np.array_equal(again.seconds, data.seconds)
    assert json.loads((tmp_path / "rollouts.json").read_text())["samples"] == 200


def test_retraining_on_the_same_seeded_data_gives_the_same_model():
    task = load_task("pour_package")
    data = collect(task, 20, seed=1)
    a = train(task, data.x, data.seconds, seed=5, max_iter=300)
    b = train(task, data.x, data.seconds, seed=5, max_iter=300)
    for wa, wb in zip(
        a.network.coefs_ + a.network.intercepts_,
        b.network.coefs_ + b.network.intercepts_,
        strict=True,
    ):
        assert np.array_equal(wa, wb)
    c = train(task, data.x, data.seconds, seed=6, max_iter=300)
    assert not np.array_equal(a.network.coefs_[0], c.network.coefs_[0])


def test_save_and_load_give_the_same_predictions(tmp_path: Path):
    task = load_task("pour_package")
    data = collect(task, 20, seed=1)
    model = train(task, data.x, data.seconds, max_iter=200)
    save(model, tmp_path)
    loaded = load(tmp_path, task)
    assert np.allclose(loaded.predict_seconds(data.x), model.predict_seconds(data.x))
    with np.load(tmp_path / "qr.npz", allow_pickle=False) as z:  # no pickled objects inside
        assert all(z[k].dtype != object for k in z.files)


@pytest.mark.parametrize("name", builtin_tasks())
def test_shipped_model_ranks_every_impossible_step_below_every_possible_one(name):
    task = load_task(name)
    world = World(task)
    assert shipped_model_folder(task) is not None
    q = robot_q(world)
    assert isinstance(q, LearnedRobotQ)
    states = world.rollout(world.initial_state(), task.steps)
    values = {}
    for state, step in zip(states, task.steps, strict=True):
        start = world.route(state, step.primitive)[0]
        values[step.index] = q.values(state, step, [start])[0]
        assert q.feasible(state, step) == (step.robot.success > 0), step.number
    cannot = [v for i, v in values.items() if task.steps[i].robot.success == 0]
    can = [v for i, v in values.items() if task.steps[i].robot.success > 0]
    assert max(cannot) < min(can)
    assert all(-task.timeout_s <= v <= 0 for v in values.values())


def test_low_success_costs_more_than_a_similar_high_success_step():
    task = load_task("pack_gift_box")
    world = World(task)
    q = robot_q(world)
    states = world.rollout(world.initial_state(), task.steps)
    tissue, car = task.steps[1], task.steps[2]  # both pickplace(..., box) from the coffee table
    assert tissue.robot.success < car.robot.success
    at = ["coffee_table"]
    assert q.values(states[1], tissue, at)[0] < q.values(states[2], car, at)[0] - 20


def test_a_model_for_another_task_is_a_clear_error():
    folder = shipped_model_folder(load_task("pour_package"))
    assert folder is not None
    with pytest.raises(RobotQError, match="micobot train-qr --task pack_gift_box"):
        load(folder, load_task("pack_gift_box"))


@pytest.mark.parametrize("broken", ["weights", "schema", "not_ours", "missing"])
def test_a_corrupt_or_missing_model_is_a_clear_error(tmp_path: Path, broken: str):
    task = load_task("pour_package")
    source = shipped_model_folder(task)
    assert source is not None
    for name in ("qr.npz", "qr.json"):
        (tmp_path / name).write_bytes((source / name).read_bytes())
    if broken == "weights":
        (tmp_path / "qr.npz").write_bytes(b"PK\x03\x04 this is not a zip file")
        expected = "qr.npz"
    elif broken == "schema":
        (tmp_path / "qr.json").write_text("{not json")
        expected = "qr.json"
    elif broken == "not_ours":
        (tmp_path / "qr.json").write_text(json.dumps({"format": "something-else"}))
        expected = "not a micobot Q_R model"
    else:
        (tmp_path / "qr.npz").unlink()
        expected = "qr.npz"
    with pytest.raises(RobotQError, match=expected):
        load(tmp_path, task)


def test_train_qr_reports_held_out_errors_and_reuses_its_rollouts(tmp_path: Path):
    task = load_task("pour_package")
    _, errors = train_qr(task, tmp_path, rollouts=30, seed=2)
    assert [e.step for e in errors] == list(range(5))
    assert all(e.samples > 0 for e in errors)
    impossible = errors[3]
    assert impossible.empirical_s == task.timeout_s
    assert impossible.error_s < 5.0
    stamp = (tmp_path / "rollouts.npz").stat().st_mtime_ns
    train_qr(task, tmp_path, rollouts=30, seed=2)
    assert (tmp_path / "rollouts.npz").stat().st_mtime_ns == stamp
    assert "held_out_errors_s" in json.loads((tmp_path / "qr.json").read_text())


def test_robot_q_by_name():
    world = World(load_task("pour_package"))
    assert isinstance(robot_q(world, "prior"), PriorRobotQ)
    assert isinstance(robot_q(world, "default"), LearnedRobotQ)
    with pytest.raises(RobotQError):
        robot_q(world, "/no/such/folder")


def test_shipped_models_record_the_command_that_made_them():
    for name in builtin_tasks():
        folder = shipped_model_folder(load_task(name))
        assert folder is not None
        schema = json.loads((folder / "qr.json").read_text())
        assert schema["command"].startswith(f"micobot train-qr --task {name}")
        assert schema["rollouts_per_step"] == 100


def test_cli_train_then_plan_and_run_with_the_model(tmp_path: Path):
    out = micobot("train-qr", "--task", "pour_package", "--rollouts", "20", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "empirical s" in out.stdout
    plan = micobot("plan", "--json", "--qr", str(tmp_path))
    assert plan.returncode == 0, plan.stderr
    assert json.loads(plan.stdout)["infeasible_for_robot"] == [4]
    prior = json.loads(micobot("plan", "--json", "--qr", "prior").stdout)
    learned = json.loads(plan.stdout)
    assert prior["steps"][0]["q_robot"] != learned["steps"][0]["q_robot"]
    run = micobot("run", "--json", "--qr", str(tmp_path))
    assert run.returncode == 0, run.stderr
    bad = micobot("plan", "--qr", str(tmp_path / "nothing"))
    assert bad.returncode == 2
    assert "Traceback" not in bad.stderr
    assert "train-qr" in bad.stderr


def test_a_fit_that_stops_before_converging_says_so_in_its_schema():
    task = load_task("pour_package")
    data = collect(task, 20, seed=1)
    cut_short = train(task, data.x, data.seconds, seed=5, max_iter=3)
    assert cut_short.schema["iterations"] == 3
    assert cut_short.schema["converged"] is False
    enough = train(task, data.x, data.seconds, seed=5, max_iter=3000)
    assert enough.schema["converged"] is (enough.schema["iterations"] < 3000)
