"""Eq. 1's dynamic programme: the reduced problem's tables, solved over plain lists or
numpy arrays, and the feasibility check that relaxation weighs constraints with.

:mod:`micobot.allocation` holds the problem, the public solvers and the relaxation; this
module is their machinery. Rows of every table: 0 the robot, 1 the human (:data:`AGENTS`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from micobot.agent import Agent
from micobot.constraints import Budget, Compiled
from micobot.errors import AllocationTooLarge, InfeasibleAllocation

if TYPE_CHECKING:
    from micobot.allocation import AllocationProblem

AGENTS = (Agent.ROBOT, Agent.HUMAN)
"""The row order of every table."""


MAX_DP_CELLS = 50_000_000
"""The largest dynamic programme solved (steps x places x budget sizes), about 50 MB."""
MAX_DP_BUDGETS = 16
"""The most cardinality budgets one programme carries (each is an axis of its tables;
numpy stops at 64, and 16 budgets of the smallest size already make 65,536 states per
place)."""
MAX_LIST_PLACES = 12
"""Up to this many places, a programme without budgets runs over plain Python lists: per
step a few list comprehensions over the places cost less than numpy's four calls there
(1.1 to 2× faster at 4 to 11 places and 8 to 37 steps, slower from 16 places on;
docs/performance.md). Every built-in task has 4 to 11."""


@dataclass(frozen=True)
class Segment:
    """Steps ``start .. stop - 1``, over which the same budgets are live (``axes``)."""

    start: int
    stop: int
    axes: tuple[int, ...]


@dataclass(frozen=True)
class Layout:
    """A reduced problem and its tables: which budgets are axes at which steps."""

    compiled: Compiled
    segments: tuple[Segment, ...]
    cells: int


def layout(problem: AllocationProblem, compiled: Compiled) -> Layout | None:
    """The reduced problem (:meth:`Compiled.reduced`) and its tables' shapes, or ``None``
    when it is infeasible.

    A budget is an axis of the tables only over its window, from the first step it counts
    to the last: before the window nothing has been spent from it, and after it nothing
    more can be.

    Raises:
        AllocationTooLarge: past :data:`MAX_DP_BUDGETS` budgets live at once or
            :data:`MAX_DP_CELLS` states.
    """
    T, L = problem.q_robot.shape
    if not compiled.budgets:  # nothing to reduce: the programme finds infeasibility itself
        return Layout(compiled, (Segment(0, T, ()),), T * 2 * L)
    reduced = compiled.reduced(problem.last_doer)
    if reduced is None:
        return None
    windows = []
    for b in reduced.budgets:
        steps = np.flatnonzero(b.scope)
        windows.append((int(steps[0]), int(steps[-1])))
    cuts = sorted({0, T, *(lo for lo, _ in windows), *(hi + 1 for _, hi in windows)})
    segments, cells, widest = [], 0, 0
    for start, stop in itertools.pairwise(cuts):
        axes = tuple(j for j, (lo, hi) in enumerate(windows) if lo <= start and stop - 1 <= hi)
        segments.append(Segment(start, stop, axes))
        cells += (stop - start) * 2 * L * math.prod(reduced.budgets[j].count + 1 for j in axes)
        widest = max(widest, len(axes))
    if widest > MAX_DP_BUDGETS:
        raise AllocationTooLarge(
            f"{widest} cardinality constraints at once (limit {MAX_DP_BUDGETS}); "
            "keep at most one or two 'at most k steps' limits"
        )
    if cells > MAX_DP_CELLS:
        raise AllocationTooLarge(
            f"{len(reduced.budgets)} cardinality constraint(s) over {T} steps make {cells:,} "
            f"states (limit {MAX_DP_CELLS:,}); keep at most one or two 'at most k steps' limits"
        )
    return Layout(reduced, tuple(segments), cells)


def solve(problem: AllocationProblem, layout: Layout) -> tuple[tuple[Agent, ...], float]:
    """The optimal allocation and its objective (Eq. 1), ties to the robot."""
    if not layout.compiled.budgets and problem.q_robot.shape[1] <= MAX_LIST_PLACES:
        return _solve_lists(problem, layout.compiled)
    return _solve_arrays(problem, layout)


def _start(problem: AllocationProblem) -> tuple[int, int, list[int]]:
    """Who did the step before the first (row 0 the robot, 1 the human), where the other
    agent stands, and ``prev_end[t]``: where whoever did step ``t - 1`` stands before
    step ``t``."""
    first_prev = problem.last_doer or Agent.ROBOT
    starts = {Agent.ROBOT: problem.robot_at, Agent.HUMAN: problem.human_at}
    prev_end = [starts[first_prev], *problem.end[:-1].tolist()]
    return AGENTS.index(first_prev), starts[first_prev.other], prev_end


def _spends(budgets: Sequence[Budget], n_steps: int) -> list[tuple[int, int]]:
    """Per step, for the robot and the human: the budgets doing it spends from (a bitmask)."""
    masks = [[0, 0] for _ in range(n_steps)]
    for j, b in enumerate(budgets):
        g = AGENTS.index(b.agent)
        for t in np.flatnonzero(b.scope).tolist():
            masks[t][g] |= 1 << j
    return [(r, h) for r, h in masks]


def _solve_lists(problem: AllocationProblem, compiled: Compiled) -> tuple[tuple[Agent, ...], float]:
    """The programme without budgets in plain Python: per step, two lists over the other
    agent's place, faster up to :data:`MAX_LIST_PLACES` places than numpy's calls.

    ``values[t] = (V0, V1)``: ``V0[l]`` is the best value of steps ``t ..`` when the robot
    did step ``t - 1`` and the human stands at ``l``; ``V1`` the same with the roles
    swapped. The choices are not stored: the walk forward adds up the same two floats
    again, so it compares exactly what the backward pass compared. Ties go to the robot.
    """
    T, L = problem.q_robot.shape
    p, other_at, prev_end = _start(problem)
    W = problem.weighted(compiled)
    robot, human = W[0].tolist(), W[1].tolist()
    bound = compiled.same_as_prev.tolist()
    V0, V1 = [0.0] * L, [0.0] * L
    values = [(V0, V1)] * (T + 1)
    for t in range(T - 1, -1, -1):
        e, r, h = prev_end[t], robot[t], human[t]
        s0, s1 = r[e], h[e]  # the previous doer goes on from where step t - 1 ended
        if bound[t]:
            V0, V1 = [s0 + v for v in V0], [s1 + v for v in V1]
        else:
            c0, c1 = V0[e], V1[e]  # the other agent took over: the previous doer waits at e
            # From p = 0: the robot goes on, or the human takes over; from p = 1 the
            # robot takes over, or the human goes on. (One pass each: the walrus saves
            # building the two options as lists; the lengths are L by construction.)
            V0, V1 = (
                [a if (a := s0 + v) >= (b := w + c1) else b for v, w in zip(V0, h, strict=False)],
                [a if (a := w + c0) >= (b := s1 + v) else b for v, w in zip(V1, r, strict=False)],
            )
        values[t] = (V0, V1)
    best = values[0][p][other_at]
    if best == -math.inf:
        raise InfeasibleAllocation("no allocation satisfies the constraints")
    allocation = []
    for t in range(T):
        if not bound[t]:
            (n0, n1), e, r, h = values[t + 1], prev_end[t], robot[t], human[t]
            if p == 0:
                g = int(h[other_at] + n1[e] > r[e] + n0[other_at])
            else:
                g = int(h[e] + n1[other_at] > r[other_at] + n0[e])
            if g != p:
                other_at = e
            p = g
        allocation.append(AGENTS[p])
    return tuple(allocation), best


def _solve_arrays(problem: AllocationProblem, layout: Layout) -> tuple[tuple[Agent, ...], float]:
    """The programme over numpy tables, one segment of live budgets at a time, last first.

    ``P[p, l, b...]``: the best value of steps ``t ..`` when row ``p`` did step ``t - 1``
    and the other agent stands at ``l`` with ``b - 1`` left of each live budget. Index 0
    of a budget axis holds ``-inf`` (overspent), so spending from a budget is a view of
    ``P``, not a copy. ``Y[g, p]``: the same, given that ``g`` does step ``t``; ties go to
    the robot.
    """
    T, L = problem.q_robot.shape
    compiled = layout.compiled
    budgets = compiled.budgets
    p, other_at, prev_end = _start(problem)
    W = problem.weighted(compiled)  # (2, T, L)
    w_same = W[:, np.arange(T), prev_end].T.copy()  # (T, 2): the previous doer does step t
    w_other = W.transpose(1, 0, 2).copy()  # (T, 2, L): the other agent does it from l
    bound = compiled.same_as_prev.tolist()
    spends = _spends(budgets, T)
    # human_does[t][p, l, b...]: from that state the human does step t (None: step t goes
    # to whoever did step t - 1).
    human_does: list[np.ndarray | None] = [None] * T
    axes: tuple[int, ...] = ()
    P = np.zeros((2, L))
    for seg in reversed(layout.segments):
        n = len(seg.axes)
        sizes = [budgets[j].count + 1 for j in seg.axes]
        # What follows the segment, in its layout: a budget whose window starts after the
        # segment still has its whole count; one whose window ends inside it is no axis of
        # what follows (nothing there spends from it).
        follows = P[
            (
                slice(None),
                slice(None),
                *[slice(1, None) if j in seg.axes else budgets[j].count + 1 for j in axes],
            )
        ].reshape(2, L, *[s if j in axes else 1 for j, s in zip(seg.axes, sizes, strict=True)])
        P = np.full((2, L, *(s + 1 for s in sizes)), -np.inf)
        value = P[(slice(None), slice(None), *[slice(1, None)] * n)]
        value[...] = follows
        axes = seg.axes
        Y = np.empty((2, 2, L, *sizes))
        Y4 = Y.reshape(4, L, *sizes)
        went_on, took_over = Y4[0::3], Y4[1:3]  # Y[g, g] and Y[g, 1 - g], by g
        ws = w_same[seg.start : seg.stop].reshape(-1, 2, 1, *[1] * n)
        wo = w_other[seg.start : seg.stop].reshape(-1, 2, L, *[1] * n)
        row = P.strides[0]
        steps = [P.strides[2 + k] for k in range(n)]
        views: dict[tuple[int, int], np.ndarray] = {}
        gathers: dict[tuple[int, int, int], np.ndarray] = {}
        for t in range(seg.stop - 1, seg.start - 1, -1):
            key = spends[t]
            nxt = views.get(key)
            if nxt is None:
                # Row g reads index b (b - 1 left) on the axes g spends from, b + 1 on the rest.
                start = [
                    g * row + sum(s for k, s in enumerate(steps) if not key[g] >> axes[k] & 1)
                    for g in (0, 1)
                ]
                nxt = views[key] = np.ndarray(
                    (2, L, *sizes),
                    np.float64,
                    buffer=P,
                    offset=start[0],
                    strides=(start[1] - start[0], *P.strides[1:]),
                )
            e = prev_end[t]
            i = t - seg.start
            if bound[t]:
                np.add(ws[i], nxt, out=value)  # numpy buffers the overlap
                continue
            gather = gathers.get((*key, e))
            if gather is None:
                gather = gathers[(*key, e)] = nxt[:, e, None]
            np.add(ws[i], nxt, out=went_on)
            np.add(wo[i], gather, out=took_over)
            np.maximum(Y[0], Y[1], out=value)
            human_does[t] = np.greater(Y[1], Y[0])
    left = [b.count for b in budgets]
    best = float(P[(p, other_at, *[left[j] + 1 for j in axes])])
    if best == -np.inf:
        raise InfeasibleAllocation("no allocation satisfies the constraints")
    live: list[tuple[int, ...]] = [()] * T
    for seg in layout.segments:
        live[seg.start : seg.stop] = [seg.axes] * (seg.stop - seg.start)
    allocation = []
    for t in range(T):
        choice = human_does[t]
        g = p if choice is None else int(choice[(p, other_at, *[left[j] for j in live[t]])])
        if g != p:
            other_at = prev_end[t]
        if mask := spends[t][g]:
            for j in range(len(budgets)):
                if mask >> j & 1:
                    left[j] -= 1
        p = g
        allocation.append(AGENTS[g])
    return tuple(allocation), best


def satisfiable(reduced: Compiled, charge: Callable[[int], None]) -> bool:
    """Whether some allocation satisfies a reduced set (:meth:`Compiled.reduced`), without
    Eq. 1's values: only the budgets can still conflict.

    The steps tied together by bundles go to one agent as a group; each budget left counts
    free steps only, so giving every group to the other agent spends nothing from it.
    Budgets of one agent alone are therefore always met; budgets of both are weighed by
    the counts left after each group, a set of at most ``prod(count + 1)`` vectors, each
    one charged to ``charge``.
    """
    budgets = reduced.budgets
    if len({b.agent for b in budgets}) < 2:
        return True
    starts = np.flatnonzero(~reduced.same_as_prev)
    if starts.size == 0 or starts[0] != 0:
        starts = np.concatenate(([0], starts))
    scopes = np.stack([b.scope for b in budgets]).astype(np.int64)  # (budgets, T)
    spent = np.add.reduceat(scopes, starts, axis=1).T.tolist()  # per group, per budget
    robot = [b.agent is Agent.ROBOT for b in budgets]
    lefts = {tuple(b.count for b in budgets)}
    for group in spent:
        if not any(group):
            continue
        charge(len(lefts))
        by_robot = [c if r else 0 for c, r in zip(group, robot, strict=True)]
        by_human = [0 if r else c for c, r in zip(group, robot, strict=True)]
        lefts = {
            after
            for left in lefts
            for cost in (by_robot, by_human)
            if min(after := tuple(x - c for x, c in zip(left, cost, strict=True))) >= 0
        }
        if not lefts:
            return False
    return True
