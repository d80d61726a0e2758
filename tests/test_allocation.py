"""Eq. 1: the dynamic programme against brute force, and its behaviour on the paper's tasks."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from micobot.agent import Agent
from micobot.allocation import (
    AllocationProblem,
    Allocator,
    solve_brute,
    solve_dp,
    solve_relaxed,
)
from micobot.constraints import (
    Assign,
    AtMost,
    Bundle,
    Constraint,
    ConstraintSet,
    Forbid,
    compile_constraints,
    parse_constraint,
)
from micobot.errors import AllocationTooLarge, ConstraintError, InfeasibleAllocation
from micobot.qfunctions import HumanQ, PriorRobotQ
from micobot.taskfile import builtin_tasks, load_task
from micobot.testing import random_constraints, random_problem, random_task
from micobot.world import World

PAPER_TASKS = ("pour_package", "assemble_car", "pack_gift_box")
R, H = Agent.ROBOT, Agent.HUMAN


def allocator(name: str, solver: str = "dp") -> Allocator:
    world = World(load_task(name))
    return Allocator(world, PriorRobotQ(world), HumanQ(world), solver)  # type: ignore[arg-type]


def outcome(problem, constraints, solver):
    try:
        solution, relaxed = solve_relaxed(problem, constraints, solver=solver)
    except InfeasibleAllocation:
        return "infeasible"
    return solution.allocation, solution.objective, tuple(map(str, relaxed))


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    n_steps=st.integers(1, 12),
    n_places=st.integers(1, 6),
    ties=st.booleans(),
    n_constraints=st.integers(0, 6),
)
def test_dp_equals_brute_force_with_relaxation(seed, n_steps, n_places, ties, n_constraints):
    rng = np.random.default_rng(seed)
    problem = random_problem(rng, n_steps, n_places, ties=ties)
    constraints = random_constraints(rng, n_steps, n_constraints)
    assert outcome(problem, constraints, "dp") == outcome(problem, constraints, "brute")


def test_random_constraint_sets_often_force_relaxation():
    """The property above is only as good as its inputs: many of them must need relaxing."""
    rng = np.random.default_rng(7)
    relaxed = infeasible = 0
    for _ in range(300):
        n = int(rng.integers(1, 13))
        problem = random_problem(rng, n, int(rng.integers(1, 7)))
        constraints = random_constraints(rng, n, int(rng.integers(0, 7)))
        compiled = compile_constraints(constraints, n, 0, problem.last_doer)
        try:
            solve_dp(problem, compiled)
        except InfeasibleAllocation:
            infeasible += 1
            _, dropped = solve_relaxed(problem, constraints)
            relaxed += bool(dropped)
    assert infeasible >= 30
    assert relaxed == infeasible  # hard constraints alone are always satisfiable here


@settings(max_examples=300, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_steps=st.integers(1, 10), ties=st.booleans())
def test_dp_equals_brute_force_without_constraints_or_infeasible(seed, n_steps, ties):
    rng = np.random.default_rng(seed)
    problem = random_problem(rng, n_steps, 4, ties=ties)
    constraints = random_constraints(rng, n_steps, 4)
    compiled = compile_constraints(constraints, n_steps, 0, problem.last_doer)
    try:
        expected = solve_brute(problem, compiled)
    except InfeasibleAllocation:
        with pytest.raises(InfeasibleAllocation):
            solve_dp(problem, compiled)
        return
    got = solve_dp(problem, compiled)
    assert got == expected
    assert got.objective == problem.evaluate(got.allocation)
    assert compiled.satisfied(got.allocation, problem.last_doer)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_steps=st.integers(1, 9), p_help=st.floats(0.05, 1.0))
def test_dp_equals_brute_force_on_random_task_files(seed, n_steps, p_help):
    task = random_task(np.random.default_rng(seed), n_steps)
    world = World(task)
    plans = [
        Allocator(world, PriorRobotQ(world), HumanQ(world), solver).allocate(
            world.initial_state(),
            alpha=task.alpha,
            p_help=p_help,
            constraints=ConstraintSet.for_task(task),
        )
        for solver in ("dp", "brute")
    ]
    assert plans[0].allocation == plans[1].allocation
    assert plans[0].objective == plans[1].objective


@pytest.mark.parametrize("name", PAPER_TASKS)
@pytest.mark.parametrize(("first", "last_doer"), [(1, R), (1, H), (3, H), (3, R), (2, None)])
def test_dp_equals_brute_force_mid_plan(name, first, last_doer):
    """Replanning after some steps: bundles straddling the boundary bind to who did the last."""
    dp, brute = allocator(name, "dp"), allocator(name, "brute")
    world = dp.world
    state = world.initial_state()
    for step in world.task.steps[:first]:
        state = world.apply(state, step.primitive, H if step.index % 2 else R, step=step)
    a, b = (
        solver.allocate(
            state,
            alpha=3.0,
            p_help=0.6,
            constraints=ConstraintSet.for_task(world.task),
            first=first,
            last_doer=last_doer,
        )
        for solver in (dp, brute)
    )
    assert a.allocation == b.allocation
    assert a.objective == b.objective
    assert [s.step.index for s in a.steps] == list(range(first, len(world.task.steps)))
    relaxed = {str(c) for c in a.relaxed}
    for bundle in world.task.bundles:
        straddles = bundle.start < first <= bundle.stop - 1
        if (
            straddles
            and last_doer is not None
            and f"{bundle.start + 1}-{bundle.stop} together" not in relaxed
        ):
            for s in a.steps:
                if s.step.index in bundle:
                    assert s.agent is last_doer


def test_ties_go_to_the_robot():
    q = -np.full((6, 3), 10.0)
    problem = AllocationProblem(q, q / 2.0, np.zeros(6, dtype=int), 0, 0, 2.0)
    compiled = compile_constraints([], 6)
    for solve in (solve_dp, solve_brute):
        assert solve(problem, compiled).allocation == (R,) * 6


def test_hard_contradiction_is_infeasible():
    problem = random_problem(np.random.default_rng(0), 4)
    hard = [Forbid(2, R, hard=True), Assign(2, R, hard=True)]
    for solver in ("dp", "brute"):
        with pytest.raises(InfeasibleAllocation):
            solve_relaxed(problem, hard, solver=solver)  # type: ignore[arg-type]


def test_relaxation_drops_the_newest_conflicting_constraint_and_keeps_the_rest():
    problem = random_problem(np.random.default_rng(1), 6)
    constraints: list[Constraint] = [
        Forbid(0, R, hard=True),
        Assign(1, H, said_at=0),
        AtMost(H, 1, said_at=1),  # conflicts with the hard constraint and step 2 to H
        Assign(4, R, said_at=2),  # conflicts with nothing
        Assign(0, R, said_at=3),  # conflicts with the hard constraint
    ]
    solution, dropped = solve_relaxed(problem, constraints)
    assert [str(c) for c in dropped] == ["H<=1", "1=R"]
    assert solution.allocation[0] is H
    assert solution.allocation[1] is H
    assert solution.allocation[4] is R


def test_no_remaining_steps():
    alloc = allocator("pour_package")
    world = alloc.world
    state = world.initial_state()
    for step in world.task.steps:
        state = world.apply(state, step.primitive, R, step=step)
    plan = alloc.allocate(state, alpha=10, p_help=1, first=len(world.task.steps))
    assert plan.steps == ()
    assert plan.objective == 0.0


def test_constraint_on_unknown_step_is_a_clear_error():
    with pytest.raises(ConstraintError, match="steps 1 to 5, not 9"):
        allocator("pour_package").allocate(
            World(load_task("pour_package")).initial_state(),
            alpha=10,
            p_help=1,
            constraints=[parse_constraint("9=H")],
        )


def test_long_plans_solve_exactly_and_consistently():
    rng = np.random.default_rng(3)
    problem = random_problem(rng, 400, 10)
    limit = AtMost(H, 40, said_at=99)
    constraints = [*random_constraints(rng, 400, 12, infeasible_robot=0.05), limit]
    solution, relaxed = solve_relaxed(problem, constraints)
    assert len(solution.allocation) == 400
    assert solution.objective == problem.evaluate(solution.allocation)
    assert limit not in relaxed
    assert sum(a is H for a in solution.allocation) <= 40
    kept = [c for c in constraints if c not in relaxed]
    assert compile_constraints(kept, 400, 0, problem.last_doer).satisfied(
        solution.allocation, problem.last_doer
    )


def test_too_many_budgets_is_a_clear_error_not_a_memory_error():
    problem = random_problem(np.random.default_rng(4), 600, 10)
    budgets = [AtMost(H, 100 + k, frozenset(range(k, 600, 2 + k))) for k in range(4)]
    with pytest.raises(AllocationTooLarge, match="cardinality constraint"):
        solve_dp(problem, compile_constraints(budgets, 600))


def test_implied_budgets_are_pruned():
    everything = AtMost(H, 2)
    some = AtMost(H, 3, frozenset({0, 1, 2, 3}))
    compiled = compile_constraints([everything, some, AtMost(H, 2)], 10)
    assert len(compiled.budgets) == 1
    assert compiled.budgets[0].count == 2
    assert compiled.budgets[0].scope.all()


# -- Eq. 1 on the paper's tasks (and ours) -----------------------------------------------

WEIGHTS = [(alpha, p) for alpha in (0.1, 0.3, 1.0, 3.0, 10.0, 30.0) for p in (0.05, 0.3, 0.7, 1.0)]


@pytest.mark.parametrize("name", builtin_tasks())
@pytest.mark.parametrize("hierarchy", [True, False])
def test_infeasible_robot_steps_always_go_to_the_human(name, hierarchy):
    alloc = allocator(name)
    task = alloc.world.task
    cannot = [s.index for s in task.steps if s.robot.success == 0.0]
    assert cannot
    for alpha, p in WEIGHTS:
        constraints = ConstraintSet.for_task(task, hierarchy=hierarchy)
        plan = alloc.allocate(
            alloc.world.initial_state(), alpha=alpha, p_help=p, constraints=constraints
        )
        assert all(plan.allocation[i] is H for i in cannot)
        assert set(plan.infeasible_for_robot) == set(cannot)
    # ... even when the human asks the robot to do them.
    asks = ConstraintSet.for_task(task, hierarchy=hierarchy)
    for i, step in enumerate(cannot):
        asks = asks.add(Assign(step, R, said_at=i))
    plan = alloc.allocate(alloc.world.initial_state(), alpha=1.0, p_help=1.0, constraints=asks)
    assert all(plan.allocation[i] is H for i in cannot)
    assert sorted(c.step for c in plan.relaxed if isinstance(c, Assign)) == cannot


@pytest.mark.parametrize("name", builtin_tasks())
@pytest.mark.parametrize("hierarchy", [True, False])
def test_human_effort_never_rises_as_the_human_weight_rises(name, hierarchy):
    alloc = allocator(name)
    task = alloc.world.task
    constraints = ConstraintSet.for_task(task, hierarchy=hierarchy)
    weights = sorted({a / p for a, p in WEIGHTS} | set(np.geomspace(0.05, 2000, 40)))
    efforts = []
    for w in weights:
        plan = alloc.allocate(
            alloc.world.initial_state(), alpha=w, p_help=1.0, constraints=constraints
        )
        efforts.append(plan.human_effort_s)
    assert all(b <= a + 1e-9 for a, b in itertools.pairwise(efforts))
    assert efforts[0] > efforts[-1]  # the sweep really moves the allocation


@pytest.mark.parametrize("name", PAPER_TASKS)
def test_a_stated_constraint_is_honoured_unless_infeasible(name):
    """A constraint the person states is kept unless the robot's incapabilities rule it
    out; the plan's bundles give way to it first."""
    alloc = allocator(name)
    task = alloc.world.task
    n = len(task.steps)
    base = ConstraintSet.for_task(task)
    hard = [Forbid(s.index, R, hard=True) for s in task.steps if s.robot.success == 0.0]
    candidates: list[Constraint] = [Assign(s, a) for s in range(n) for a in (R, H)]
    candidates += [Forbid(s, a) for s in range(n) for a in (R, H)]
    candidates += [AtMost(H, k) for k in range(n)] + [AtMost(R, k) for k in range(n)]
    counts = {"honoured": 0, "ungrouped": 0, "relaxed": 0}

    def possible(constraints: list[Constraint]) -> bool:
        compiled = compile_constraints(constraints, n)
        return any(compiled.satisfied(a) for a in itertools.product((R, H), repeat=n))

    for c in candidates:
        for p_help in (1.0, 0.3):
            plan = alloc.allocate(
                alloc.world.initial_state(), alpha=10.0, p_help=p_help, constraints=base.add(c)
            )
            kept = [x for x in [*hard, *base, c] if x not in plan.relaxed]
            assert compile_constraints(kept, n).satisfied(plan.allocation)
            if possible([*hard, *base, c]):
                assert plan.relaxed == ()
                counts["honoured"] += 1
            elif possible([*hard, c]):
                assert c not in plan.relaxed
                assert plan.relaxed
                assert all(isinstance(x, Bundle) for x in plan.relaxed)
                counts["ungrouped"] += 1
            else:
                assert plan.relaxed == (c,)
                counts["relaxed"] += 1
    assert all(counts.values()), counts


def test_a_split_lets_the_robot_take_part_of_a_bundle():
    """pour_package: bringing the scissors (3) is bundled with opening (4), which only the
    human can do; once the human agrees to split that abstract step, the robot fetches."""
    alloc = allocator("pour_package")
    task = alloc.world.task
    bundled = ConstraintSet.for_task(task)
    plan = alloc.allocate(alloc.world.initial_state(), alpha=10, p_help=1, constraints=bundled)
    assert plan.allocation[2:4] == (H, H)
    split = bundled.untie(task.bundles[1])
    plan = alloc.allocate(alloc.world.initial_state(), alpha=10, p_help=1, constraints=split)
    assert plan.allocation[2:4] == (R, H)


def test_plan_values_add_up():
    alloc = allocator("serve_dinner")
    task = alloc.world.task
    plan = alloc.allocate(
        alloc.world.initial_state(), alpha=10, p_help=0.5, constraints=ConstraintSet.for_task(task)
    )
    assert len(plan.steps) == len(task.steps) >= 30
    assert math.isclose(sum(s.weighted for s in plan.steps), plan.objective, rel_tol=1e-12)
    for s in plan.steps:
        expected = s.q_robot if s.agent is R else s.q_human * 10 / 0.5
        assert s.weighted == pytest.approx(expected)
    assert plan.human_effort_s == pytest.approx(sum(-s.q_human for s in plan.steps if s.agent is H))


def test_bundle_keeps_an_abstract_step_with_one_agent():
    alloc = allocator("pack_gift_box")
    task = alloc.world.task
    for alpha, p in WEIGHTS:
        plan = alloc.allocate(
            alloc.world.initial_state(),
            alpha=alpha,
            p_help=p,
            constraints=ConstraintSet.for_task(task),
        )
        for bundle in task.bundles:
            assert len({plan.allocation[i] for i in bundle}) == 1


def test_bundle_constraint_type_rejects_empty_ranges():
    with pytest.raises(ConstraintError):
        Bundle(3, 2)


def test_the_plans_bundles_give_way_to_what_the_person_said():
    """Step 4 only the person can do; they agreed to it and refused step 3, its bundle-mate.
    The grouping goes, not the refusal; a bundle someone said is relaxed like any other."""
    problem = random_problem(np.random.default_rng(2), 6)
    said: list[Constraint] = [
        Forbid(3, R, hard=True),
        Assign(3, H, said_at=1),
        Forbid(2, H, said_at=2),
    ]
    solution, dropped = solve_relaxed(problem, [Bundle(2, 3), *said])
    assert dropped == (Bundle(2, 3),)
    assert solution.allocation[2] is R
    assert solution.allocation[3] is H
    solution, dropped = solve_relaxed(problem, [Bundle(2, 3, said_at=0), *said])
    assert dropped == (Forbid(2, H, said_at=2),)  # the newest, as ever
