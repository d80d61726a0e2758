"""Hostile programs through the host: sandbox-clean code whose calls the host must survive.

The sandbox's own battery (``test_sandbox.py``) stops at the worker. These programs pass
the allow-list and run to their end in the worker; what they attack is the host code that
consumes their calls (``constraints_from_calls`` -> the solver's allocation -> the
decision). Each must cost counted faults, never the episode.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from micobot.agent import Agent
from micobot.allocation import (
    MAX_DP_CELLS,
    AllocationProblem,
    Allocator,
    dp_cells,
    solve_dp,
    solve_relaxed,
)
from micobot.constraints import Assign, AtMost, Constraint, compile_constraints
from micobot.errors import AllocationTooLarge, MicobotError, ProgramError
from micobot.program.api import ALLOCATION_API, Program, constraints_from_calls
from micobot.program.metaplanner import Context, OfflineMetaPlanner
from micobot.program.sandbox import Call, Sandbox
from micobot.qfunctions import HumanQ, PriorRobotQ
from micobot.robot import MicobotPolicy
from micobot.sim import Collaboration, HumanProfile, OfflineHuman, layout_task, run_episode
from micobot.taskfile import load_task
from micobot.world import World

DINNER = load_task("serve_dinner")
PAIRS = list(itertools.combinations(range(1, len(DINNER.steps) + 1), 2))

HUGE_INT = "x = 10\n" + "x = x * x\n" * 14 + "assign(x, 'R')\n"
"""10 ** 16384: 16,385 digits, past what Python writes in decimal by default."""
MANY_LIMITS = "".join(f"at_most('H', 1, [{a}, {b}])\n" for a, b in PAIRS[:40])
"""40 independent budgets: 2 ** 40 states per place, 176 TiB of tables."""
TOO_MANY_AXES = "".join(f"at_most('H', 0, [{a}, {b}])\n" for a, b in PAIRS[:70])
"""70 budgets of size 1: few states, but more axes than numpy's 64."""
HOSTILE = {"huge_int": HUGE_INT, "many_limits": MANY_LIMITS, "too_many_axes": TOO_MANY_AXES}


@pytest.fixture(scope="module")
def sandbox():
    with Sandbox() as box:
        yield box


class HostileMeta:
    """Writes the same hostile allocation program on every try."""

    def __init__(self, allocation: str) -> None:
        self.allocation, self.calls = allocation, 0
        self.strategy = OfflineMetaPlanner()

    def write(self, context: Context, *, feedback: str | None = None) -> Program:
        self.calls += 1
        return Program(self.allocation, self.strategy.write(context).selection)


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_a_program_the_sandbox_runs_cleanly_is_a_fault_for_the_host_not_a_crash(sandbox, name):
    source = HOSTILE[name]
    calls = sandbox.run(source, {"heard": None, "next_step": 1}, ALLOCATION_API)
    assert calls  # it ran to its end in the worker: the host is what it attacks
    with pytest.raises(ProgramError) as info:
        constraints_from_calls(calls, DINNER, 0)
    assert len(str(info.value)) < 400


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_a_hostile_program_every_turn_costs_counted_faults_and_the_episode_finishes(sandbox, name):
    layout = layout_task(DINNER)
    sim = Collaboration(DINNER, layout, OfflineHuman(HumanProfile(p_help=1.0)))
    policy = MicobotPolicy(DINNER, runner=sandbox)
    meta = HostileMeta(HOSTILE[name])
    policy.planner.meta = meta
    result = run_episode(sim, policy, 0)
    assert result.summary["termination"] in ("success", "max_steps", "failure", "refused")
    assert meta.calls >= 5  # every try of the first turn was made
    assert policy.planner.faults.faults >= 5
    assert any(
        "at most" in m or "calls" in m or "number" in m for m in policy.planner.faults.messages
    )


def _problem(steps: int, places: int = 3) -> AllocationProblem:
    rng = np.random.default_rng(0)
    return AllocationProblem(
        -rng.random((steps, places)),
        -rng.random((steps, places)),
        rng.integers(0, places, steps),
        0,
        1,
        1.0,
    )


def test_the_solver_checks_its_state_space_before_allocating():
    problem = _problem(len(DINNER.steps))
    many = [AtMost(Agent.HUMAN, 1, frozenset({a - 1, b - 1})) for a, b in PAIRS[:40]]
    compiled = compile_constraints(many, len(DINNER.steps), 0, None)
    assert len(compiled.budgets) == 40
    with pytest.raises(AllocationTooLarge):
        dp_cells(problem, compiled)
    with pytest.raises(AllocationTooLarge):  # not numpy's MemoryError or ValueError
        solve_dp(problem, compiled)
    live = [AtMost(Agent.HUMAN, 1, frozenset({0, s, 36})) for s in range(1, 36)]
    compiled = compile_constraints(live, len(DINNER.steps), 0, None)
    assert len(compiled.budgets) == 35  # every one an axis over all 37 steps
    with pytest.raises(AllocationTooLarge, match="35 cardinality constraints at once"):
        solve_dp(problem, compiled)


def test_limits_of_zero_are_no_axes_but_forbid_their_steps():
    problem = _problem(len(DINNER.steps))
    zeros = [AtMost(Agent.HUMAN, 0, frozenset({a - 1, b - 1})) for a, b in PAIRS[:70]]
    compiled = compile_constraints(zeros, len(DINNER.steps), 0, None)
    assert len(compiled.budgets) > 62  # more than numpy's 64 axes, had they been axes
    assert dp_cells(problem, compiled) == len(DINNER.steps) * 2 * 3
    assert solve_dp(problem, compiled).allocation == (Agent.ROBOT,) * len(DINNER.steps)


def test_relaxation_has_a_work_budget_over_all_its_attempts():
    problem = _problem(len(DINNER.steps))
    limits: list[Constraint] = [
        AtMost(Agent.HUMAN, 1, frozenset({a - 1, b - 1}), said_at=i)
        for i, (a, b) in enumerate(PAIRS[:12])
    ]
    limits += [AtMost(Agent.HUMAN, 3, frozenset(range(8)), said_at=20)]
    limits += [Assign(s, Agent.HUMAN, said_at=30 + s) for s in range(8)]  # conflicts: relax
    _, relaxed = solve_relaxed(problem, limits)
    assert relaxed
    kept = [c for c in limits if c not in relaxed]
    solve = dp_cells(problem, compile_constraints(kept, len(DINNER.steps), 0, None))
    assert 0 < solve <= MAX_DP_CELLS
    # the checks that weighed each constraint count too, not the final solve alone
    with pytest.raises(AllocationTooLarge):
        solve_relaxed(problem, limits, max_cells=solve)
    solve_relaxed(problem, limits, max_cells=solve + 30 * len(DINNER.steps))


_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(10**40), max_value=10**40)
    | st.builds(pow, st.just(10), st.sampled_from([19, 400, 5000, 16384]))  # huge, lazily
    | st.sampled_from([0, 1, 5, 37, 38])
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8)
    | st.sampled_from(["H", "R", "h", "robot"]),
    lambda inner: (
        st.lists(inner, max_size=6) | st.dictionaries(st.text(max_size=3), inner, max_size=3)
    ),
    max_leaves=12,
)
_CALLS = st.lists(
    st.builds(
        Call,
        st.sampled_from([*ALLOCATION_API, "ask", "nope"]),
        st.lists(_VALUES, max_size=4).map(tuple),
    ),
    max_size=60,
)


@settings(max_examples=150, deadline=None)
@given(calls=_CALLS)
def test_any_calls_are_constraints_or_a_program_error_and_the_solver_copes(calls):
    try:
        constraints, _ = constraints_from_calls(calls, DINNER, 0)
    except ProgramError as exc:
        message = str(exc)
    else:
        message = ""
    if message:
        assert len(message) < 1000
        return
    world = World(DINNER)
    allocator = Allocator(world, PriorRobotQ(world), HumanQ(world))
    try:
        plan = allocator.allocate(
            world.initial_state(), alpha=10.0, p_help=0.5, constraints=constraints
        )
    except MicobotError:
        return
    assert len(plan.allocation) == len(DINNER.steps)
