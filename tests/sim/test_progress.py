"""The plan's progress: each step done, planned or open, and by whom."""

from __future__ import annotations

from micobot.agent import Agent
from micobot.sim.progress import StepState, latest_allocation, plan_progress
from micobot.sim.terminal import plan_tree
from micobot.taskfile import load_task

TASK = load_task("pour_package")


def test_done_steps_keep_their_agent_and_the_allocation_plans_the_rest():
    done = (Agent.ROBOT, Agent.ROBOT, None, None, None)
    rows = plan_progress(TASK, done, 2, "HHR", 2)
    assert [r.state for r in rows] == [StepState.DONE] * 2 + [StepState.PLANNED] * 3
    assert [r.agent for r in rows] == [
        Agent.ROBOT,
        Agent.ROBOT,
        Agent.HUMAN,
        Agent.HUMAN,
        Agent.ROBOT,
    ]
    assert [r.next for r in rows] == [False, False, True, False, False]
    assert [r.abstract for r in rows] == [0, 0, 1, 1, 2]
    assert rows[2].primitive == "pickplace(scissors, coffee_table)"


def test_steps_outside_the_allocation_are_open():
    rows = plan_progress(TASK, (None,) * 5, 0, "", 0)
    assert all(r.state is StepState.OPEN and r.agent is None for r in rows)


def test_latest_allocation_reads_a_policys_annotations():
    assert latest_allocation({"allocation": "HR", "allocation_from": 4}, 3) == ("HR", 3)
    assert latest_allocation({}, 2) == ("", 2)


def test_plan_tree_renders_the_progress():
    text = plan_tree(TASK, (Agent.ROBOT, None, None, None, None), 1, "RHHR", 1, 0.42)
    assert "p_H (the robot's estimate that you help when asked): 0.42" in text
    assert "1. pickplace(bowl, coffee_table)  [done by the robot]" in text
    assert "2. pickplace(package, coffee_table)  [robot (planned), next]" in text
    assert "3. pickplace(scissors, coffee_table)  [you (planned)]" in text
