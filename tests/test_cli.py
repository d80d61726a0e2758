"""The command line, run as a user runs it (subprocess smoke tests with tiny budgets)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from micobot.taskfile import builtin_task_text
from tests.clirun import micobot


def test_plan_json_has_the_documented_fields():
    out = micobot("plan", "--task", "pour_package", "--json")
    assert out.returncode == 0, out.stderr
    plan = json.loads(out.stdout)
    assert plan["allocation"] == ["R", "R", "H", "H", "R"]
    assert plan["relaxed"] == []
    assert [s["step"] for s in plan["steps"]] == [1, 2, 3, 4, 5]
    for s in plan["steps"]:
        assert set(s) >= {"step", "primitive", "agent", "q_robot", "q_human", "weighted"}
    assert plan["objective"] == pytest.approx(sum(s["weighted"] for s in plan["steps"]))
    assert plan["infeasible_for_robot"] == [4]


def test_plan_reports_relaxed_constraints_and_honours_the_rest():
    out = micobot(
        "plan", "-t", "pour_package", "--json", "-c", "4=R", "-c", "5=H", "--robot-p-help", "0.5"
    )
    assert out.returncode == 0, out.stderr
    plan = json.loads(out.stdout)
    assert plan["relaxed"] == ["4=R"]
    assert plan["allocation"][3] == "H"
    assert plan["allocation"][4] == "H"
    assert plan["p_help"] == 0.5


def test_plan_split_and_solvers_agree():
    args = ("plan", "-t", "pack_gift_box", "--json", "--split", "3", "--alpha", "2")
    dp, brute = (json.loads(micobot(*args, "--solver", s).stdout) for s in ("dp", "brute"))
    assert dp["allocation"] == brute["allocation"]
    assert dp["objective"] == brute["objective"]
    assert dp["alpha"] == 2


def test_plan_human_table_output():
    out = micobot("plan", "--task", "assemble_car")
    assert out.returncode == 0, out.stderr
    assert "Assemble toy car" in out.stdout
    assert "objective" in out.stdout


def test_plan_accepts_a_task_file_path(tmp_path: Path):
    path = tmp_path / "mine.yaml"
    path.write_text(builtin_task_text("pour_package").replace("name: pour_package", "name: mine"))
    out = micobot("plan", "--task", str(path), "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["task"] == "mine"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("plan", "--task", "no_such_task"), "unknown task 'no_such_task'"),
        (("plan", "--robot-p-help", "0"), "(0, 1]"),
        (("plan", "-c", "robot does it"), "cannot read the constraint"),
        (("plan", "-c", "9=H"), "steps 1 to 5"),
        (("plan", "--split", "7"), "abstract steps 1 to 3"),
        (("plan", "--solver", "magic"), "--solver: 'magic' is not one of dp, brute"),
    ],
)
def test_bad_input_is_a_clear_error(args, message):
    out = micobot(*args)
    assert out.returncode == 2
    assert message in out.stdout + out.stderr
    assert "Traceback" not in out.stderr


def test_tasks_list_and_show():
    listed = micobot("tasks")
    assert listed.returncode == 0
    for name in ("pour_package", "assemble_car", "pack_gift_box", "serve_dinner"):
        assert name in listed.stdout
    shown = micobot("tasks", "show", "pack_gift_box")
    assert shown.returncode == 0
    assert "cut_put(tape, scissors, box)" in shown.stdout
    assert "robot cannot" in shown.stdout


def test_tasks_validate(tmp_path: Path):
    good = tmp_path / "good.yaml"
    good.write_text(builtin_task_text("pour_package"))
    bad = tmp_path / "bad.yaml"
    bad.write_text(builtin_task_text("pour_package").replace("pickplace(bowl", "pickplce(bowl"))
    ok = micobot("tasks", "validate", str(good))
    assert ok.returncode == 0
    assert "5 steps" in ok.stdout
    failed = micobot("tasks", "validate", str(good), str(bad))
    assert failed.returncode == 1
    assert "bad.yaml" in failed.stderr
    assert "plan[0].steps[0].do" in failed.stderr  # square brackets survive rich's markup
    assert "did you mean 'pickplace'" in failed.stderr
