r"""Eq. 1: the optimal allocation of the remaining steps, exactly, and its brute-force reference.

The paper maximises

.. math:: \sum_t w_t \, Q_{g_t}(s_t, a_t), \quad w_t = \alpha / p_H \text{ if } g_t = H
          \text{ else } 1,

over every allocation ``g`` satisfying the dialog's constraints, by enumerating all
``2^T`` allocations. Object state after a step does not depend on who did it; only where
each agent stands does. Before step ``t`` one agent stands where step ``t - 1`` ended, so
the state of a dynamic programme is (who did the previous step, where the other agent
stands, what is left of each cardinality budget): ``O(T * L * B)`` for ``L`` places and
budget sizes ``B``, against ``2^T``. The budgets are those of the reduced constraints
(:meth:`~micobot.constraints.Compiled.reduced`: a step that must go to an agent comes off
its budgets), and each is part of the state only over its window of steps.

Ties are broken deterministically towards the robot: among optimal allocations, the one
giving the robot the earliest step where they differ. Both solvers sum the objective
from the last step backwards, so they agree to the last bit.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from micobot import dp
from micobot.agent import Agent
from micobot.constraints import (
    Bundle,
    Compiled,
    Constraint,
    Forbid,
    check_steps,
    compile_constraints,
)
from micobot.dp import MAX_DP_BUDGETS as MAX_DP_BUDGETS  # re-exported: the solver's limits
from micobot.dp import MAX_DP_CELLS as MAX_DP_CELLS
from micobot.dp import MAX_LIST_PLACES as MAX_LIST_PLACES
from micobot.errors import AllocationTooLarge, InfeasibleAllocation
from micobot.qfunctions import QFunction, cache_key, row_key
from micobot.task import Step, Task
from micobot.taskcache import BoundedCache, world_key
from micobot.world import World, WorldState

Solver = Literal["dp", "brute"]
_AGENTS = dp.AGENTS  # column order of every table
MAX_BRUTE_STEPS = 22
"""Brute force's limit: 2^22 allocations take about a minute in Python."""
MAX_RELAX_CELLS = 4 * MAX_DP_CELLS
"""The most DP states one :func:`solve_relaxed` call may weigh over all its attempts: the
host's work per turn is bounded whatever a program asks for."""


@dataclass(frozen=True)
class AllocationProblem:
    """Eq. 1 over ``T`` steps, with places abstracted to indices ``0 .. L - 1``.

    Attributes:
        q_robot: ``(T, L)``: Q_R of step ``t`` with the robot standing at place ``l``.
        q_human: ``(T, L)``: Q_H likewise.
        end: ``(T,)``: the place where whoever does step ``t`` stands afterwards.
        robot_at: Where the robot stands before the first step.
        human_at: Where the human stands before the first step.
        human_weight: ``alpha / p_H``.
        last_doer: Who did the step before the first, if anyone (for bundles).
    """

    q_robot: np.ndarray
    q_human: np.ndarray
    end: np.ndarray
    robot_at: int
    human_at: int
    human_weight: float
    last_doer: Agent | None = None

    @property
    def n_steps(self) -> int:
        return int(self.q_robot.shape[0])

    def weighted(self, compiled: Compiled) -> np.ndarray:
        """``(2, T, L)`` weighted Q values, ``-inf`` where a step may not go to an agent."""
        w = np.empty((2, *self.q_robot.shape))
        w[0] = self.q_robot
        np.multiply(self.q_human, self.human_weight, out=w[1])
        w[~compiled.allowed.T] = -np.inf
        return w

    def trace(self, allocation: Sequence[Agent]) -> list[tuple[float, float, int, int]]:
        """Per step: Q_R and Q_H where the robot and human stand, and those two places."""
        robot, human, out = self.robot_at, self.human_at, []
        for t, agent in enumerate(allocation):
            out.append((float(self.q_robot[t, robot]), float(self.q_human[t, human]), robot, human))
            if agent is Agent.ROBOT:
                robot = int(self.end[t])
            else:
                human = int(self.end[t])
        return out

    def evaluate(self, allocation: Sequence[Agent]) -> float:
        """The objective of Eq. 1 for ``allocation``, summed from the last step back."""
        total = 0.0
        for (qr, qh, _, _), agent in reversed(
            list(zip(self.trace(allocation), allocation, strict=True))
        ):
            total = (qr * 1.0 if agent is Agent.ROBOT else qh * self.human_weight) + total
        return total


@dataclass(frozen=True)
class Solution:
    allocation: tuple[Agent, ...]
    objective: float


def dp_cells(problem: AllocationProblem, compiled: Compiled) -> int:
    """The number of states :func:`solve_dp` would hold for this problem (0 when its
    budgets make it infeasible, which it finds without tables).

    Raises:
        AllocationTooLarge: past :data:`MAX_DP_BUDGETS` budgets live at once or
            :data:`MAX_DP_CELLS` states; nothing has been allocated then.
    """
    tables = dp.layout(problem, compiled)
    return 0 if tables is None else tables.cells


def solve_dp(problem: AllocationProblem, compiled: Compiled) -> Solution:
    """The exact optimum by dynamic programming over (previous doer, other's place, budgets).

    Solves the reduced problem (:meth:`Compiled.reduced`), each budget an axis only over
    its window of steps (:func:`dp_cells`).

    Raises:
        InfeasibleAllocation: when no allocation satisfies ``compiled``.
        AllocationTooLarge: see :func:`dp_cells`.
    """
    if problem.n_steps == 0:
        return Solution((), 0.0)
    tables = dp.layout(problem, compiled)  # the state space is checked before anything is allocated
    if tables is None:
        raise InfeasibleAllocation("no allocation satisfies the constraints")
    return Solution(*dp.solve(problem, tables))


def solve_brute(problem: AllocationProblem, compiled: Compiled) -> Solution:
    """The reference: every one of the ``2^T`` allocations, in order, robot first.

    Plain Python over lists, sharing nothing with :func:`solve_dp` but the problem.

    Raises:
        InfeasibleAllocation: when no allocation satisfies ``compiled``.
    """
    T = problem.n_steps
    if T > MAX_BRUTE_STEPS:
        raise AllocationTooLarge(
            f"brute force would try 2^{T} allocations; it stops at {MAX_BRUTE_STEPS} steps: "
            "use the DP"
        )
    weighted = (problem.q_robot.tolist(), (problem.q_human * problem.human_weight).tolist())
    end = problem.end.tolist()
    best, best_value = None, -math.inf
    for allocation in itertools.product(_AGENTS, repeat=T):
        if not compiled.satisfied(allocation, problem.last_doer):
            continue
        at = {Agent.ROBOT: problem.robot_at, Agent.HUMAN: problem.human_at}
        values = []
        for t, agent in enumerate(allocation):
            values.append(weighted[agent is Agent.HUMAN][t][at[agent]])
            at[agent] = end[t]
        total = 0.0
        for v in reversed(values):
            total = v + total
        if total > best_value:
            best, best_value = allocation, total
    if best is None:
        raise InfeasibleAllocation("no allocation satisfies the constraints")
    return Solution(best, best_value)


SOLVERS = {"dp": solve_dp, "brute": solve_brute}


def solve_relaxed(
    problem: AllocationProblem,
    constraints: Sequence[Constraint],
    *,
    first: int = 0,
    solver: Solver = "dp",
    max_cells: int = MAX_RELAX_CELLS,
) -> tuple[Solution, tuple[Constraint, ...]]:
    """Solve under ``constraints``, relaxing the newest ones that make it infeasible.

    When the whole set is infeasible, soft constraints are taken from the oldest to the
    newest and each is kept only if it leaves a feasible problem: the newest constraint
    in a conflict is the one dropped (the paper's relaxation), and constraints that
    conflict with nothing are kept. The plan's own bundles (said at -1) come after every
    dialog constraint: what the person said outranks a grouping that only shapes how the
    robot talks (a refused step is not asked for again because its bundle-mate was
    agreed). Hard constraints are never dropped.

    With the ``"dp"`` solver, "feasible" is decided without Eq. 1's values (the reduced
    constraints, then the budgets' counts alone), and Eq. 1 is solved once, on what is
    kept. The ``"brute"`` reference solves every set it weighs, and must agree.

    Returns:
        The solution and the constraints that were dropped, in the order they were weighed
        (dialog constraints as said, then the plan's bundles).

    Raises:
        InfeasibleAllocation: when the hard constraints alone admit no allocation.
        AllocationTooLarge: when the solve's state space passes :data:`MAX_DP_CELLS`, or
            the work of every check and the solve together passes ``max_cells``.
    """
    n = first + problem.n_steps
    spent = 0

    def charge(cells: int) -> None:
        nonlocal spent
        spent += cells
        if spent > max_cells:
            raise AllocationTooLarge(
                f"relaxing {len(constraints)} constraints would weigh more than "
                f"{max_cells:,} states; say fewer 'at most k steps' limits at once"
            )

    def compiled(kept: Iterable[Constraint], onto: Compiled | None = None) -> Compiled:
        return compile_constraints(kept, n, first, problem.last_doer, onto=onto)

    def feasible(candidate: Compiled) -> bool:
        if solver == "brute":
            charge(1)
            try:
                solve_brute(problem, candidate)
            except InfeasibleAllocation:
                return False
            return True
        charge(problem.n_steps)
        reduced = candidate.reduced(problem.last_doer)
        return reduced is not None and dp.satisfiable(reduced, charge)

    def solve(candidate: Compiled) -> Solution:
        if solver == "brute":
            return solve_brute(problem, candidate)
        tables = dp.layout(problem, candidate)
        if tables is None:
            raise InfeasibleAllocation("no allocation satisfies the constraints")
        charge(tables.cells)
        return Solution(*dp.solve(problem, tables))

    everything = compiled(constraints)
    if feasible(everything):
        return solve(everything), ()
    kept = [c for c in constraints if c.hard]
    base = compiled(kept)
    if not feasible(base):
        raise InfeasibleAllocation("the hard constraints alone admit no allocation")
    dropped = []

    def order(c: Constraint) -> tuple[bool, int]:
        return (isinstance(c, Bundle) and c.said_at < 0, c.said_at)

    for c in sorted((c for c in constraints if not c.hard), key=order):
        candidate = compiled([c], onto=base)
        if feasible(candidate):
            kept.append(c)
            base = candidate
        else:
            dropped.append(c)
    return solve(base), tuple(dropped)


_Tables = tuple[np.ndarray, np.ndarray, np.ndarray, tuple[Forbid, ...]]
SHARED_TABLES = 4096
"""How many states' Q tables a process keeps for all its allocators (each read-only; one
of a 37-step task over 12 places is about 7 kB, so at most about 30 MB)."""
_SHARED: BoundedCache[_Tables] = BoundedCache(SHARED_TABLES)
_Row = tuple[np.ndarray, np.ndarray, int, bool]
SHARED_ROWS = 1 << 16
"""How many steps' rows (Q_R and Q_H over every site, the end site, the robot's
feasibility) a process keeps for all its allocators (about 0.3 kB each over 12 places)."""
_ROWS: BoundedCache[_Row] = BoundedCache(SHARED_ROWS)
_ROLLOUTS: BoundedCache[tuple[WorldState, ...]] = BoundedCache(SHARED_TABLES)
SHARED_PLANS = 8192
"""How many plans a process keeps for all its allocators: a call with the same tables, state
(positions included), constraints, p_H, alpha, first step and last doer as one before gets
the same (frozen) plan; 68% of a bench sweep's calls do."""
_PLANS: BoundedCache[Plan] = BoundedCache(SHARED_PLANS)


@dataclass(frozen=True)
class PlannedStep:
    """One remaining step of an allocation, with the values Eq. 1 weighed."""

    step: Step
    agent: Agent
    q_robot: float
    q_human: float
    weighted: float


def human_run(
    task: Task, agents: Sequence[Agent], first: int, *, hierarchy: bool
) -> tuple[int, ...]:
    """The steps from ``first`` on that ``agents`` gives the human in a row, within
    ``first``'s abstract step (only ``first`` itself without the plan hierarchy): what the
    robot asks for at once. ``agents`` holds the agent of each step from ``first`` on.
    Empty when ``first`` is the robot's."""
    stop = task.bundles[task.steps[first].abstract].stop if hierarchy else first + 1
    run: list[int] = []
    for step, agent in zip(range(first, stop), agents, strict=False):
        if agent is not Agent.HUMAN:
            break
        run.append(step)
    return tuple(run)


@dataclass(frozen=True)
class Plan:
    """The optimal allocation of the remaining steps.

    Attributes:
        steps: Each remaining step, in plan order, with its agent and Q values (the Q of
            each agent where that agent would stand, under this allocation).
        objective: Eq. 1's value (weighted seconds, at most zero).
        relaxed: The dialog constraints dropped to make the problem feasible.
        infeasible_for_robot: The steps the robot cannot do (hard constraints).
        alpha: The human-effort factor used.
        p_help: The probability of human help used.
    """

    steps: tuple[PlannedStep, ...]
    objective: float
    relaxed: tuple[Constraint, ...]
    infeasible_for_robot: tuple[int, ...]
    alpha: float
    p_help: float

    @property
    def allocation(self) -> tuple[Agent, ...]:
        return tuple(s.agent for s in self.steps)

    @property
    def human_effort_s(self) -> float:
        """The human's allocated effort: the sum of ``|Q_H|`` over the human's steps."""
        return sum(-s.q_human for s in self.steps if s.agent is Agent.HUMAN)


class Allocator:
    """Builds Eq. 1 for a task's remaining steps from Q-functions and solves it.

    Args:
        world: The task's forward model.
        q_robot: The robot's Q-function (its ``feasible`` gives the hard constraints).
        q_human: The human's Q-function.
        solver: ``"dp"`` (exact, polynomial) or ``"brute"`` (the reference, ``2^T``).
    """

    def __init__(
        self, world: World, q_robot: QFunction, q_human: QFunction, solver: Solver = "dp"
    ) -> None:
        if solver not in SOLVERS:
            raise ValueError(f"unknown solver {solver!r}: use one of {', '.join(SOLVERS)}")
        self.world, self.q_robot, self.q_human, self.solver = world, q_robot, q_human, solver
        self._place_index = {p: i for i, p in enumerate(world.sites)}
        self._cache: dict[object, _Tables] = {}
        self._world_key = world_key(world)

    def problem(
        self,
        state: WorldState,
        *,
        alpha: float,
        p_help: float,
        first: int = 0,
        last_doer: Agent | None = None,
    ) -> tuple[AllocationProblem, list[Forbid]]:
        """Eq. 1's tables for steps ``first ..`` from ``state``, and the robot's hard limits."""
        if not 0.0 < p_help <= 1.0:
            raise ValueError(f"p_help must be in (0, 1], got {p_help}")
        if alpha <= 0.0:
            raise ValueError(f"alpha must be positive, got {alpha}")
        q_robot, q_human, end, hard = self._tables(state, first)
        index = self._place_index
        problem = AllocationProblem(
            q_robot, q_human, end, index[state.robot], index[state.human], alpha / p_help, last_doer
        )
        return problem, list(hard)

    def _tables(self, state: WorldState, first: int) -> _Tables:
        """Q tables over every site for steps ``first ..``, cached by the objects' state.

        The tables do not depend on where the agents stand (every site is a column), so a
        turn that only moved or spoke reuses them. Q-functions must be pure functions of
        (state, step, sites), as the protocol says, for this to hold; one that learns (the
        robot's experience) says so by a ``version`` that changes with what it learnt.

        When the world and both Q-functions have content keys
        (:func:`~micobot.qfunctions.cache_key`), the tables are shared by every allocator
        in the process (issue 19: a new episode's allocator otherwise starts empty and
        misses half its calls). The key then holds everything they are made from, the
        robot's experience included, so an episode never meets tables made from another's
        attempts; they are read-only.
        """
        objects = (first, tuple(sorted(state.locations.items())), state.flags)
        keys = (self._world_key, cache_key(self.q_robot), cache_key(self.q_human))
        if None not in keys:
            return _SHARED.get((*keys, *objects), lambda: self._make_tables(state, first))
        key = (*objects, getattr(self.q_robot, "version", 0))
        cached = self._cache.get(key)
        if cached is not None:
            return cached
        if len(self._cache) >= 256:
            self._cache.pop(next(iter(self._cache)))
        self._cache[key] = self._make_tables(state, first)
        return self._cache[key]

    def _make_tables(self, state: WorldState, first: int) -> _Tables:
        steps = self.world.task.steps[first:]
        states = self._rollout(state, first)
        T, L = len(steps), len(self.world.sites)
        q_robot, q_human = np.empty((T, L)), np.empty((T, L))
        end = np.empty(T, dtype=int)
        hard = []
        for t, (s, step) in enumerate(zip(states, steps, strict=True)):
            q_robot[t], q_human[t], end[t], feasible = self._row(s, step)
            if not feasible:
                hard.append(
                    Forbid(step.index, Agent.ROBOT, hard=True, reason="the robot cannot do it")
                )
        for table in (q_robot, q_human, end):
            table.setflags(write=False)
        return q_robot, q_human, end, tuple(hard)

    def _rollout(self, state: WorldState, first: int) -> tuple[WorldState, ...]:
        """The states before steps ``first ..``, shared by the process's allocators: the
        robot's experience makes new tables for a state whose rollout is already known.
        Kept by the objects' state, as the tables are (the rows do not depend on where the
        agents stand)."""

        def roll() -> tuple[WorldState, ...]:
            return tuple(self.world.rollout(state, self.world.task.steps[first:]))

        if self._world_key is None:
            return roll()
        return _ROLLOUTS.get((self._world_key, first, *state.objects), roll)

    def _row(self, state: WorldState, step: Step) -> _Row:
        """One step's row of the tables, shared by every allocator in the process.

        The tables of a new state often differ from an old one's in no row: the state
        after a step done is the one the old rollout foresaw for it, and the robot's
        experience changes only the rows of the steps it tried. So each row is kept by the
        step, the objects' state before it and each Q-function's
        :func:`~micobot.qfunctions.row_key` (for the robot's experience, the attempts at
        that step alone).
        """
        keys = (self._world_key, row_key(self.q_robot, step), row_key(self.q_human, step))
        if None in keys:
            return self._make_row(state, step)
        return _ROWS.get((*keys, step.index, *state.objects), lambda: self._make_row(state, step))

    def _make_row(self, state: WorldState, step: Step) -> _Row:
        places = self.world.sites
        robot = np.asarray(self.q_robot.values(state, step, places), dtype=float)
        human = np.asarray(self.q_human.values(state, step, places), dtype=float)
        robot.setflags(write=False)
        human.setflags(write=False)
        end = self._place_index[self.world.end_site(state, step.primitive)]
        return robot, human, end, bool(self.q_robot.feasible(state, step))

    def allocate(
        self,
        state: WorldState,
        *,
        alpha: float,
        p_help: float,
        constraints: Iterable[Constraint] = (),
        first: int = 0,
        last_doer: Agent | None = None,
    ) -> Plan:
        """The optimal allocation of steps ``first ..`` (0-based) from ``state``.

        Args:
            state: The current symbolic state (with both agents' positions).
            alpha: The human-effort factor.
            p_help: The estimated probability that the human agrees when asked, in (0, 1].
            constraints: The dialog's constraints and the plan's bundles, oldest first.
            first: The first remaining step (the number of steps completed).
            last_doer: Who did step ``first - 1`` (binds the rest of its bundle).

        Raises:
            ConstraintError: when a constraint names a step the plan does not have.
        """
        constraints = list(constraints)
        check_steps(constraints, len(self.world.task.steps))
        keys = (self._world_key, cache_key(self.q_robot), cache_key(self.q_human))
        if None not in keys:
            # the plan is a pure function of all this (the tables' key, the solver and the
            # call's own arguments), and immutable: shared as the tables are (issue 19)
            key = (*keys, self.solver, state, alpha, p_help, tuple(constraints), first, last_doer)
            try:
                hash(key)
            except TypeError:  # a constraint of unhashable values: made, not shared
                pass
            else:
                return _PLANS.get(
                    key, lambda: self._allocate(state, alpha, p_help, constraints, first, last_doer)
                )
        return self._allocate(state, alpha, p_help, constraints, first, last_doer)

    def _allocate(
        self,
        state: WorldState,
        alpha: float,
        p_help: float,
        constraints: list[Constraint],
        first: int,
        last_doer: Agent | None,
    ) -> Plan:
        problem, hard = self.problem(
            state, alpha=alpha, p_help=p_help, first=first, last_doer=last_doer
        )
        solution, relaxed = solve_relaxed(
            problem, [*hard, *constraints], first=first, solver=self.solver
        )
        steps = self.world.task.steps[first:]
        planned = []
        for step, agent, (qr, qh, _, _) in zip(
            steps, solution.allocation, problem.trace(solution.allocation), strict=True
        ):
            weighted = qr if agent is Agent.ROBOT else qh * problem.human_weight
            planned.append(PlannedStep(step, agent, qr, qh, weighted))
        return Plan(
            tuple(planned),
            solution.objective,
            relaxed,
            tuple(c.step for c in hard),
            alpha,
            p_help,
        )
