"""Benchmark Eq. 1's solvers: the dynamic programme, brute force and OR-Tools CP-SAT.

Seeded random instances with T steps over 10 places, with constraints active: the robot
cannot do ~15% of the steps, the plan hierarchy bundles steps in groups of one to four,
two steps are assigned by dialog, and the human does at most (the steps forced on them + 3)
steps. Each solver gets the same compiled instance; agreement is checked on the objective
(exactly for brute force, to 1e-6 relative for CP-SAT, which optimises a scaled integer
objective) and on the allocation.

    python benchmarks/allocation.py                 # the full table
    python benchmarks/allocation.py --sizes 8 16    # some sizes only
    python benchmarks/allocation.py --targets-only  # issue 19's figures beside their targets

CP-SAT needs the ``bench`` extra (``pip install -e '.[bench]'``); without it its column
says "n/a". Timings are medians; run on a quiet machine and compare ratios within one run.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Annotated

import numpy as np
import typer

from micobot.agent import Agent
from micobot.allocation import (
    AllocationProblem,
    Allocator,
    Solution,
    solve_brute,
    solve_dp,
    solve_relaxed,
)
from micobot.constraints import (
    Assign,
    AtMost,
    Bundle,
    Compiled,
    Constraint,
    ConstraintSet,
    Forbid,
    compile_constraints,
)
from micobot.errors import AllocationTooLarge
from micobot.qfunctions import HumanQ, PriorRobotQ
from micobot.taskfile import builtin_tasks, load_task
from micobot.testing import random_problem
from micobot.world import World

SIZES = (4, 8, 12, 16, 18, 20, 32, 64, 100, 200, 500, 1000)
PLACES = 10


@dataclass(frozen=True)
class Instance:
    problem: AllocationProblem
    compiled: Compiled
    unconstrained: Compiled
    kept: list[Constraint]


def make_instance(n_steps: int, seed: int) -> Instance:
    rng = np.random.default_rng(seed)
    problem = random_problem(rng, n_steps, PLACES)
    cannot = {t for t in range(n_steps) if rng.random() < 0.15}
    constraints: list[Constraint] = [Forbid(t, Agent.ROBOT, hard=True) for t in sorted(cannot)]
    first, forced_human = 0, set(cannot)
    while first < n_steps:
        last = min(n_steps - 1, first + int(rng.integers(0, 4)))
        if last > first:
            constraints.append(Bundle(first, last))
        if cannot & set(range(first, last + 1)):
            forced_human |= set(range(first, last + 1))
        first = last + 1
    free = [t for t in range(n_steps) if t not in forced_human]
    for said_at, t in enumerate(rng.choice(free, min(2, len(free)), replace=False) if free else ()):
        constraints.append(Assign(int(t), Agent.ROBOT if said_at == 0 else Agent.HUMAN, said_at))
    constraints.append(AtMost(Agent.HUMAN, len(forced_human) + 3, said_at=5))
    # Keep what a feasible dialog would keep, then time that.
    _, relaxed = solve_relaxed(problem, constraints)
    kept = [c for c in constraints if c not in relaxed]
    return Instance(
        problem,
        compile_constraints(kept, n_steps, 0, problem.last_doer),
        compile_constraints([], n_steps, 0, problem.last_doer),
        kept,
    )


def median_seconds(fn: Callable[[], object], budget_s: float = 0.3, max_runs: int = 2000) -> float:
    times: list[float] = []
    start = time.perf_counter()
    while len(times) < max_runs and (time.perf_counter() - start < budget_s or len(times) < 5):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def solve_cpsat(problem: AllocationProblem, compiled: Compiled, workers: int = 2) -> Solution:
    """Eq. 1 as a CP-SAT model: a human/robot boolean per step, positions as integers."""
    from ortools.sat.python import cp_model

    T, L = problem.q_robot.shape
    scale = 1000.0
    qr = np.rint(problem.q_robot * scale).astype(int)
    qh = np.rint(problem.q_human * problem.human_weight * scale).astype(int)
    m = cp_model.CpModel()
    human = [m.new_bool_var(f"h{t}") for t in range(T)]
    r_at = [m.new_int_var(0, L - 1, f"r{t}") for t in range(T + 1)]
    h_at = [m.new_int_var(0, L - 1, f"p{t}") for t in range(T + 1)]
    m.add(r_at[0] == problem.robot_at)
    m.add(h_at[0] == problem.human_at)
    terms = []
    lo = int(min(qr.min(), qh.min()))
    for t in range(T):
        x = human[t]
        end = int(problem.end[t])
        m.add(r_at[t + 1] == end).only_enforce_if(~x)
        m.add(r_at[t + 1] == r_at[t]).only_enforce_if(x)
        m.add(h_at[t + 1] == end).only_enforce_if(x)
        m.add(h_at[t + 1] == h_at[t]).only_enforce_if(~x)
        c_r = m.new_int_var(lo, 0, f"cr{t}")
        c_h = m.new_int_var(lo, 0, f"ch{t}")
        m.add_element(r_at[t], qr[t].tolist(), c_r)
        m.add_element(h_at[t], qh[t].tolist(), c_h)
        y = m.new_int_var(lo, 0, f"y{t}")
        m.add(y == c_r).only_enforce_if(~x)
        m.add(y == c_h).only_enforce_if(x)
        terms.append(y)
        if not compiled.allowed[t, 0]:
            m.add(x == 1)
        if not compiled.allowed[t, 1]:
            m.add(x == 0)
        if compiled.same_as_prev[t]:
            if t > 0:
                m.add(x == human[t - 1])
            elif problem.last_doer is not None:
                m.add(x == int(problem.last_doer is Agent.HUMAN))
    for b in compiled.budgets:
        chosen = [
            human[t] if b.agent is Agent.HUMAN else ~human[t] for t in np.flatnonzero(b.scope)
        ]
        m.add(sum(chosen) <= b.count)
    m.maximize(sum(terms))
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = workers
    solver.parameters.max_time_in_seconds = 120.0
    status = solver.solve(m)
    if status != cp_model.OPTIMAL:
        raise RuntimeError(f"CP-SAT did not prove optimality (status {solver.status_name(status)})")
    allocation = tuple(Agent.HUMAN if solver.value(x) else Agent.ROBOT for x in human)
    return Solution(allocation, problem.evaluate(allocation))


def have_cpsat() -> bool:
    try:
        import ortools.sat.python.cp_model  # noqa: F401
    except ImportError:
        return False
    return True


def ratio(slow: float | None, fast: float) -> str:
    return f"{slow / fast:,.0f}×" if slow is not None else "—"


def fmt(seconds: float | None) -> str:
    if seconds is None:
        return "—"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.0f} µs"
    if seconds < 1.0:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.2f} s"


def windowed_caps(n_steps: int, seed: int) -> tuple[AllocationProblem, Compiled]:
    """The T-step instance above, its cap over every step raised by 10 (so that it still
    binds once the steps forced on the person are taken out), and four caps of one step in
    three ("H<=1@101,103,104" and the like) on steps either agent may do, outside any
    bundle, from steps 100, 300, 500 and 700 on."""
    inst = make_instance(n_steps, seed)
    c = inst.compiled
    alone = c.allowed.all(axis=1) & ~c.same_as_prev & ~np.append(c.same_as_prev[1:], False)
    caps = [
        AtMost(Agent.HUMAN, 1, frozenset(int(s) for s in np.flatnonzero(alone[lo:])[:3] + lo))
        for lo in (100, 300, 500, 700)
    ]
    kept = [
        AtMost(x.agent, x.count + 10, x.steps, x.said_at) if isinstance(x, AtMost) else x
        for x in inst.kept
    ]
    return inst.problem, compile_constraints([*kept, *caps], n_steps, 0, inst.problem.last_doer)


TARGETS = ((16, 60e-6), (200, 1e-3), (1000, 10e-3))
"""Issue 19: Eq. 1 with a cap (the instances above), T and the most seconds."""
WINDOWED_TARGET_S = 20e-3


def targets() -> None:
    """Issue 19's figures for Eq. 1, each beside its target."""
    print("| figure | target | measured | |")
    print("|---|---:|---:|---|")
    for n, limit in TARGETS:
        inst = make_instance(n, n)
        t = median_seconds(partial(solve_dp, inst.problem, inst.compiled), budget_s=1.0)
        verdict = "met" if t < limit else "not met"
        print(f"| Eq. 1 with a cap, T = {n} | under {fmt(limit)} | {fmt(t)} | {verdict} |")
    problem, compiled = windowed_caps(1000, 1000)
    try:
        solve_dp(problem, compiled)
    except AllocationTooLarge as exc:
        print(
            f"| four windowed caps, T = 1000 | under {fmt(WINDOWED_TARGET_S)} | size error "
            f"({str(exc).split(';')[0]}) | not met |"
        )
    else:
        t = median_seconds(partial(solve_dp, problem, compiled), budget_s=1.0)
        verdict = "met" if t < WINDOWED_TARGET_S else "not met"
        figure = f"| four windowed caps, T = 1000 | under {fmt(WINDOWED_TARGET_S)}"
        print(f"{figure} | {fmt(t)} | {verdict} |")


def main(
    sizes: Annotated[list[int] | None, typer.Option(help="Plan lengths T to run.")] = None,
    seed: Annotated[int, typer.Option(help="Seed of the random instances.")] = 0,
    brute_limit_s: Annotated[
        float, typer.Option(help="Stop brute force past this many seconds.")
    ] = 3.0,
    cpsat_limit_s: Annotated[
        float, typer.Option(help="Stop CP-SAT past this many seconds.")
    ] = 20.0,
    cpsat: Annotated[bool, typer.Option(help="Include OR-Tools CP-SAT.")] = True,
    targets_only: Annotated[
        bool, typer.Option(help="Only issue 19's figures beside their targets.")
    ] = False,
) -> None:
    if targets_only:
        targets()
        return
    use_cpsat = cpsat and have_cpsat()
    todo = sorted(sizes or SIZES)
    print(f"Eq. 1 solvers, random instances over {PLACES} places, seed {seed}\n")
    print(
        "| T | DP | brute force | brute / DP | CP-SAT | CP-SAT / DP "
        "| DP, no constraints | brute, no constraints | brute / DP | agree |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|:---:|")
    brute_on, cpsat_on = True, use_cpsat
    for i, n in enumerate(todo):
        inst = make_instance(n, seed + n)
        dp = solve_dp(inst.problem, inst.compiled)
        dp_free = solve_dp(inst.problem, inst.unconstrained)
        t_dp = median_seconds(partial(solve_dp, inst.problem, inst.compiled))
        t_free = median_seconds(partial(solve_dp, inst.problem, inst.unconstrained))
        agree: list[bool] = []
        t_brute = t_brute_free = t_cp = None
        if brute_on:
            t0 = time.perf_counter()
            agree.append(solve_brute(inst.problem, inst.compiled) == dp)
            t_brute = time.perf_counter() - t0
            t0 = time.perf_counter()
            agree.append(solve_brute(inst.problem, inst.unconstrained) == dp_free)
            t_brute_free = time.perf_counter() - t0
            following = todo[i + 1] if i + 1 < len(todo) else n
            brute_on = t_brute_free * 2.0 ** (following - n) < brute_limit_s
        if cpsat_on:
            runs = []
            for _ in range(3):
                t0 = time.perf_counter()
                cp = solve_cpsat(inst.problem, inst.compiled)
                runs.append(time.perf_counter() - t0)
                if runs[-1] > 1.0:
                    break
            t_cp = statistics.median(runs)
            agree.append(math.isclose(cp.objective, dp.objective, rel_tol=1e-6))
            cpsat_on = t_cp < cpsat_limit_s
        cp_cell = fmt(t_cp) if use_cpsat else "n/a"
        verdict = ("yes" if all(agree) else "**NO**") if agree else "—"
        print(
            f"| {n} | {fmt(t_dp)} | {fmt(t_brute)} | {ratio(t_brute, t_dp)} | {cp_cell} | "
            f"{ratio(t_cp, t_dp)} | {fmt(t_free)} | {fmt(t_brute_free)} | "
            f"{ratio(t_brute_free, t_free)} | {verdict} |"
        )
    print("\nWhole planning call (`Allocator.allocate`: forward model, Q tables, relaxation, DP)\n")
    print("| task | steps | median |")
    print("|---|---:|---:|")
    for name in builtin_tasks():
        task = load_task(name)
        world = World(task)
        allocator = Allocator(world, PriorRobotQ(world), HumanQ(world))
        constraints = ConstraintSet.for_task(task)
        state = world.initial_state()
        t = median_seconds(
            partial(
                allocator.allocate, state, alpha=task.alpha, p_help=0.7, constraints=constraints
            )
        )
        print(f"| {name} | {len(task.steps)} | {fmt(t)} |")
    print("\nAgainst the targets of issue 19\n")
    targets()


if __name__ == "__main__":
    typer.run(main)
