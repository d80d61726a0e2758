"""Eq. 1's reduced problem: forced steps off the caps, caps live over their windows, and
relaxation by feasibility checks, each against brute force."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from micobot.agent import Agent
from micobot.allocation import (
    MAX_DP_CELLS,
    MAX_LIST_PLACES,
    Solution,
    dp_cells,
    solve_brute,
    solve_dp,
    solve_relaxed,
)
from micobot.constraints import Assign, AtMost, Constraint, compile_constraints
from micobot.errors import InfeasibleAllocation
from micobot.testing import random_constraints, random_problem

R, H = Agent.ROBOT, Agent.HUMAN


def windowed_caps(rng: np.random.Generator, n_steps: int, count: int) -> list[Constraint]:
    """``count`` caps on short windows of steps (some steps of a window left out), each
    with a step or two assigned to its agent, so that forced steps sit inside caps; every
    second cap often limits the other agent on the same steps, so caps can conflict."""
    out: list[Constraint] = []
    caps: list[AtMost] = []
    for k in range(count):
        lo = int(rng.integers(0, n_steps))
        hi = min(n_steps, lo + int(rng.integers(3, 8)))
        steps = {s for s in range(lo, hi) if rng.random() < 0.85} or {lo}
        agent = H if rng.random() < 0.6 else R
        if k % 2 and rng.random() < 0.6:  # the other agent's cap over the last one's steps
            last = caps[-1]
            assert last.steps is not None
            steps, agent = set(last.steps), last.agent.other
        limit = int(rng.integers(0, len(steps) + 1) if rng.random() < 0.2 else rng.integers(1, 3))
        caps.append(AtMost(agent, limit, frozenset(steps), 10 + k))
        out.append(caps[-1])
        for s in rng.choice(sorted(steps), int(rng.integers(0, 2))):
            out.append(Assign(int(s), agent, said_at=20 + k))
    return out


def instance(seed: int, n_steps: int, n_caps: int, ties: bool):
    rng = np.random.default_rng(seed)
    problem = random_problem(rng, n_steps, int(rng.integers(1, 6)), ties=ties)
    constraints = random_constraints(rng, n_steps, int(rng.integers(0, 4)), infeasible_robot=0.1)
    return problem, constraints + windowed_caps(rng, n_steps, n_caps)


def examples(n: int) -> settings:
    return settings(max_examples=n, deadline=None, suppress_health_check=[HealthCheck.too_slow])


instances = given(
    seed=st.integers(0, 2**32 - 1),
    n_steps=st.integers(1, 11),
    n_caps=st.integers(0, 4),
    ties=st.booleans(),
)


@examples(300)
@instances
def test_the_reduced_constraints_admit_exactly_the_same_allocations(seed, n_steps, n_caps, ties):
    problem, constraints = instance(seed, n_steps, n_caps, ties)
    compiled = compile_constraints(constraints, n_steps, 0, problem.last_doer)
    reduced = compiled.reduced(problem.last_doer)
    for allocation in itertools.product((R, H), repeat=n_steps):
        expected = compiled.satisfied(allocation, problem.last_doer)
        assert (reduced is not None and reduced.satisfied(allocation, problem.last_doer)) == (
            expected
        )
    if reduced is not None:
        free = reduced.allowed.all(axis=1)
        for b in reduced.budgets:  # every budget left binds, over free steps only
            assert 1 <= b.count < b.scope.sum()
            assert not (b.scope & ~free).any()


def assert_dp_is_brute_force(problem, compiled) -> None:
    """The DP's allocation (ties included) and objective are brute force's, or both find
    the constraints infeasible."""
    try:
        expected = solve_brute(problem, compiled)
    except InfeasibleAllocation:
        with pytest.raises(InfeasibleAllocation):
            solve_dp(problem, compiled)
        return
    assert solve_dp(problem, compiled) == expected


@examples(400)
@instances
def test_windowed_caps_and_forced_steps_give_brute_forces_optimum(seed, n_steps, n_caps, ties):
    problem, constraints = instance(seed, n_steps, n_caps, ties)
    assert_dp_is_brute_force(
        problem, compile_constraints(constraints, n_steps, 0, problem.last_doer)
    )


@examples(400)
@instances
def test_relaxing_by_feasibility_checks_drops_what_solving_each_set_drops(
    seed, n_steps, n_caps, ties
):
    problem, constraints = instance(seed, n_steps, n_caps, ties)
    outcomes: list[tuple[Solution, tuple[Constraint, ...]] | None] = []
    for solver in ("dp", "brute"):
        try:
            solution, dropped = solve_relaxed(problem, constraints, solver=solver)
            outcomes.append((solution, dropped))
        except InfeasibleAllocation:
            outcomes.append(None)
    assert outcomes[0] == outcomes[1]
    compiled = compile_constraints(constraints, n_steps, 0, problem.last_doer)
    satisfiable = any(
        compiled.satisfied(a, problem.last_doer) for a in itertools.product((R, H), repeat=n_steps)
    )
    assert outcomes[0] is not None
    assert (outcomes[0][1] == ()) == satisfiable


def test_the_random_instances_exercise_what_the_properties_claim():
    """The properties above are only as good as their inputs: caps must often survive the
    reduction, on windows that leave part of the plan without them, on both agents at
    once (the case a feasibility check must weigh), and forced steps must often sit in a
    cap's scope."""
    counts = dict.fromkeys(("cap kept", "windowed", "both agents", "forced in cap"), 0)
    relaxed = 0
    for seed in range(400):
        n = 4 + seed % 8
        problem, constraints = instance(seed, n, 2 + seed % 3, False)
        relaxed += bool(solve_relaxed(problem, constraints)[1])
        compiled = compile_constraints(constraints, n, 0, problem.last_doer)
        reduced = compiled.reduced(problem.last_doer)
        if reduced is None:
            continue
        counts["cap kept"] += bool(reduced.budgets)
        counts["windowed"] += any(not b.scope[0] and not b.scope[-1] for b in reduced.budgets)
        counts["both agents"] += len({b.agent for b in reduced.budgets}) == 2
        one = compiled.allowed.sum(axis=1) == 1
        counts["forced in cap"] += any((b.scope & one).any() for b in compiled.budgets)
    assert min(counts.values()) >= 20, counts
    assert relaxed >= 40


def test_four_windowed_caps_on_a_thousand_steps_are_solved_exactly():
    """Four caps of 20 steps out of 60 each: carried over every step, their 21^4 budget
    states would make 3.9 billion cells; over their windows only, a few hundred thousand."""
    T = 1000
    rng = np.random.default_rng(5)
    problem = random_problem(rng, T, 10)
    caps = [
        AtMost(H, 20, frozenset(range(lo, lo + 60)), said_at=i)
        for i, lo in enumerate((100, 300, 500, 900))
    ]
    constraints = [*random_constraints(rng, T, 0, infeasible_robot=0.1), *caps]
    compiled = compile_constraints(constraints, T, 0, problem.last_doer)
    assert 2 * 10 * T * 21**4 > MAX_DP_CELLS
    assert dp_cells(problem, compiled) < 2_000_000
    solution = solve_dp(problem, compiled)
    assert compiled.satisfied(solution.allocation, problem.last_doer)
    assert solution.objective == problem.evaluate(solution.allocation)
    for cap in caps:
        assert sum(solution.allocation[s] is H for s in cap.steps or ()) <= 20
    # the caps bind: without them the human would do more of those steps
    free = solve_dp(
        problem, compile_constraints(constraints[: -len(caps)], T, 0, problem.last_doer)
    )
    assert free.objective > solution.objective


@examples(200)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_steps=st.integers(1, 10),
    n_places=st.sampled_from([1, 2, 5, MAX_LIST_PLACES, MAX_LIST_PLACES + 1, 24]),
    ties=st.booleans(),
)
def test_either_table_layout_gives_brute_forces_optimum_without_caps(seed, n_steps, n_places, ties):
    """Without caps, up to MAX_LIST_PLACES places run over plain lists and past that over
    numpy's tables: both against brute force."""
    rng = np.random.default_rng(seed)
    problem = random_problem(rng, n_steps, n_places, ties=ties)
    constraints = [c for c in random_constraints(rng, n_steps, 5) if not isinstance(c, AtMost)]
    assert_dp_is_brute_force(
        problem, compile_constraints(constraints, n_steps, 0, problem.last_doer)
    )
