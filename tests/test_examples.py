"""The examples run, and the task in docs/tasks.md is the one in examples/."""

from __future__ import annotations

import re
from pathlib import Path

from micobot.allocation import Allocator
from micobot.constraints import ConstraintSet
from micobot.qfunctions import HumanQ, PriorRobotQ
from micobot.taskfile import load_task
from micobot.testing import check_task
from micobot.world import World

ROOT = Path(__file__).resolve().parent.parent


def test_the_documented_task_is_the_example_file():
    doc = (ROOT / "docs" / "tasks.md").read_text(encoding="utf-8")
    block = re.search(r"```yaml\n(.*?)```", doc, re.DOTALL)
    assert block is not None
    example = (ROOT / "examples" / "tea_for_two.yaml").read_text(encoding="utf-8")
    assert block.group(1) in example


def test_the_example_task_loads_passes_the_contract_and_plans():
    task = load_task(ROOT / "examples" / "tea_for_two.yaml")
    check_task(task)
    world = World(task)
    plan = Allocator(world, PriorRobotQ(world), HumanQ(world)).allocate(
        world.initial_state(),
        alpha=task.alpha,
        p_help=1.0,
        constraints=ConstraintSet.for_task(task),
    )
    assert plan.allocation[-1].value == "H"  # the robot cannot open the tea


def test_the_library_example_runs_an_episode_with_a_custom_executor():
    import runpy

    namespace = runpy.run_path(str(ROOT / "examples" / "library_episode.py"))
    summary = namespace["main"]()
    assert summary["termination"] in ("success", "human_refused_twice", "max_steps")
    assert summary["faults"] == 0
