"""Q_H from stationary seconds and walking; the prior Q_R from the capability table."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from micobot.agent import Agent
from micobot.qfunctions import HumanQ, PriorRobotQ, QFunction, q_value
from micobot.taskfile import builtin_tasks, load_task
from micobot.testing import check_task
from micobot.world import World


def pour():
    task = load_task("pour_package")
    return task, World(task)


def test_human_q_is_stationary_seconds_plus_walking_at_1_4_m_per_s():
    task, world = pour()
    state = world.initial_state()
    step = task.steps[0]  # pickplace(bowl, coffee_table), from the couch
    couch, counter, table = (
        task.furniture_named(n).position for n in ("couch", "kitchen_counter", "coffee_table")
    )
    walk = math.dist(couch, counter) + math.dist(counter, table)
    assert q_value(HumanQ(world), state, step, Agent.HUMAN) == pytest.approx(-(3.0 + walk / 1.4))


def test_prior_robot_q_weighs_success_against_the_timeout():
    task, world = pour()
    state = world.initial_state()
    step = task.steps[0]
    start = task.robot.start
    assert not isinstance(start, str)
    counter, table = (task.furniture_named(n).position for n in ("kitchen_counter", "coffee_table"))
    attempt = 25.0 + (math.dist(start, counter) + math.dist(counter, table)) / 0.5
    expected = -(0.9 * attempt + 0.1 * task.timeout_s)
    assert q_value(PriorRobotQ(world), state, step, Agent.ROBOT) == pytest.approx(expected)


def test_infeasible_robot_step_costs_the_timeout_and_is_infeasible():
    task, world = pour()
    state = world.rollout(world.initial_state(), task.steps)[3]
    step = task.steps[3]
    prior = PriorRobotQ(world)
    assert not prior.feasible(state, step)
    assert np.all(prior.values(state, step, world.sites) == -task.timeout_s)
    assert HumanQ(world).feasible(state, step)


def test_values_depend_on_where_the_agent_stands():
    task, world = pour()
    state = world.initial_state()
    values = HumanQ(world).values(state, task.steps[0], ["kitchen_counter", "couch"])
    assert values[0] > values[1]  # standing by the bowl is cheaper


def test_low_success_costs_more_than_high_success_on_a_similar_step():
    task = load_task("pack_gift_box")
    world = World(task)
    states = world.rollout(world.initial_state(), task.steps)
    prior = PriorRobotQ(world)
    tissue, car = task.steps[1], task.steps[2]  # both pickplace(..., box) from the coffee table
    assert tissue.robot.success < car.robot.success
    site = ["coffee_table"]
    assert prior.values(states[1], tissue, site)[0] < prior.values(states[2], car, site)[0]


def test_a_stricter_feasibility_threshold_makes_more_steps_infeasible():
    task = load_task("pack_gift_box")
    world = World(task)
    states = world.rollout(world.initial_state(), task.steps)
    strict = PriorRobotQ(world, min_success=0.5)
    infeasible = [
        s.number for s, st in zip(task.steps, states, strict=True) if not strict.feasible(st, s)
    ]
    assert infeasible == [2, 4, 5, 6, 7]


def test_both_q_functions_meet_the_protocol():
    _, world = pour()
    assert isinstance(HumanQ(world), QFunction)
    assert isinstance(PriorRobotQ(world), QFunction)


@pytest.mark.parametrize("name", builtin_tasks())
def test_every_built_in_task_passes_the_contract_checks(name):
    check_task(load_task(name))


# -- the robot's experience within an episode ----------------------------------------------


def experienced(strength: float = 4.0):
    from micobot.qfunctions import ExperiencedRobotQ

    task, world = pour()
    return task, world, ExperiencedRobotQ(PriorRobotQ(world), task.timeout_s, strength)


def test_experience_without_attempts_is_the_base_q():
    task, world, q = experienced()
    state = world.initial_state()
    for step in task.steps:
        base = PriorRobotQ(world).values(state, step, world.sites)
        assert np.array_equal(q.values(state, step, world.sites), base)


@given(failures=st.integers(1, 6), strength=st.floats(0.5, 20.0))
@settings(max_examples=40, deadline=None)
def test_each_failure_makes_the_step_dearer_and_can_cost_more_than_one_timeout(failures, strength):
    task, world, q = experienced(strength)
    state = world.initial_state()
    step = task.steps[0]  # p = 0.9
    site = [state.robot]
    before = float(q.values(state, step, site)[0])
    costs = []
    for _ in range(failures):
        q.observe(step, succeeded=False)
        costs.append(float(q.values(state, step, site)[0]))
    assert all(b < a for a, b in zip([before, *costs], costs, strict=False))
    assert q.success(step) < step.robot.success
    # retries included: a step failed often enough costs more than a single timeout
    for _ in range(40):
        q.observe(step, succeeded=False)
    assert float(q.values(state, step, site)[0]) < -task.timeout_s


def test_successes_raise_the_estimate_and_reset_forgets():
    task, world, q = experienced()
    state = world.initial_state()
    step = task.steps[2]  # the scissors, p = 0.85
    base = float(q.values(state, step, [state.robot])[0])
    version = q.version
    q.observe(step, succeeded=True)
    assert q.version != version
    assert q.success(step) > step.robot.success
    assert float(q.values(state, step, [state.robot])[0]) > base
    q.reset()
    assert float(q.values(state, step, [state.robot])[0]) == base
    assert q.attempts == {}


def test_experience_keeps_feasibility_of_its_base():
    task, world, q = experienced()
    state = world.initial_state()
    for step in task.steps:
        assert q.feasible(state, step) == PriorRobotQ(world).feasible(state, step)
