"""Typed constraints on an allocation, as dialog produces them (the paper's C_1 ... C_n).

Four kinds: a step goes to an agent (:class:`Assign`), a step does not go to an agent
(:class:`Forbid`), an agent does at most ``k`` of some steps (:class:`AtMost`), and the
low-level steps of one abstract step go to one agent (:class:`Bundle`, the plan
hierarchy, until a split unties it). Each remembers when it was said (``said_at``, a turn
number; the plan's own bundles are said at ``-1``). A *hard* constraint, such as "the
robot cannot do this step", is never relaxed.

Steps are 0-based plan indices here; the text form (``4=H``) numbers them from 1, as
people do.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from micobot.agent import Agent
from micobot.errors import ConstraintError
from micobot.task import Task


@dataclass(frozen=True)
class _OnStep:
    step: int
    agent: Agent
    said_at: int = 0
    hard: bool = False
    reason: str = ""


@dataclass(frozen=True)
class Assign(_OnStep):
    """Step ``step`` is done by ``agent``."""

    def __str__(self) -> str:
        return f"{self.step + 1}={self.agent}"


@dataclass(frozen=True)
class Forbid(_OnStep):
    """Step ``step`` is not done by ``agent``."""

    def __str__(self) -> str:
        return f"{self.step + 1}!={self.agent}"


@dataclass(frozen=True)
class AtMost:
    """``agent`` does at most ``count`` of the remaining ``steps`` (all steps when ``None``)."""

    agent: Agent
    count: int
    steps: frozenset[int] | None = None
    said_at: int = 0
    hard: bool = False
    reason: str = ""

    def __post_init__(self) -> None:
        if self.count < 0:
            raise ConstraintError(f"at most {self.count} steps: the count must be 0 or more")

    def __str__(self) -> str:
        scope = "" if self.steps is None else "@" + _format_steps(self.steps)
        return f"{self.agent}<={self.count}{scope}"


@dataclass(frozen=True)
class Bundle:
    """Steps ``first`` to ``last`` (inclusive, contiguous) go to one agent."""

    first: int
    last: int
    said_at: int = -1
    hard: bool = False
    reason: str = ""

    def __post_init__(self) -> None:
        if self.last < self.first:
            raise ConstraintError(f"bundle {self.first + 1}-{self.last + 1}: the range is empty")

    @property
    def steps(self) -> range:
        return range(self.first, self.last + 1)

    def __str__(self) -> str:
        return f"{self.first + 1}-{self.last + 1} together"


Constraint = Assign | Forbid | AtMost | Bundle

_STEP = re.compile(r"^\s*(\d+)\s*(!=|=)\s*([A-Za-z]+)\s*$")
_ATMOST = re.compile(r"^\s*([A-Za-z]+)\s*<=\s*(\d+)\s*(?:@\s*([\d,\s-]+))?\s*$")
_BUNDLE = re.compile(r"^\s*(\d+)\s*-\s*(\d+)\s*(?:together)?\s*$")
CONSTRAINT_SYNTAX = (
    "write N=H or N=R (step N to an agent), N!=R (not to the robot), H<=K (the human does at "
    "most K steps; H<=K@3-5,8 for some steps only) or N-M together (one agent does N to M)"
)


def parse_constraint(text: str, said_at: int = 0) -> Constraint:
    """Read a constraint from its text form, steps numbered from 1.

    Raises:
        ConstraintError: with the accepted forms, when ``text`` is none of them.
    """
    try:
        if m := _STEP.match(text):
            step, agent = int(m.group(1)) - 1, Agent.parse(m.group(3))
            kind = Assign if m.group(2) == "=" else Forbid
            if step < 0:
                raise ConstraintError(f"'{text}': steps are numbered from 1")
            return kind(step, agent, said_at)
        if m := _ATMOST.match(text):
            scope = _parse_steps(m.group(3)) if m.group(3) else None
            return AtMost(Agent.parse(m.group(1)), int(m.group(2)), scope, said_at)
        if m := _BUNDLE.match(text):
            first, last = int(m.group(1)) - 1, int(m.group(2)) - 1
            if first < 0:
                raise ConstraintError(f"'{text}': steps are numbered from 1")
            return Bundle(first, last, said_at)
    except ValueError as exc:
        raise ConstraintError(f"'{text}': {exc}") from None
    raise ConstraintError(f"cannot read the constraint '{text}': {CONSTRAINT_SYNTAX}")


def _format_steps(steps: Iterable[int]) -> str:
    """``{1, 3, 4}`` (0-based) as ``2,4-5``."""
    runs: list[list[int]] = []
    for s in sorted(steps):
        if runs and s == runs[-1][1] + 1:
            runs[-1][1] = s
        else:
            runs.append([s, s])
    return ",".join(f"{a + 1}" if a == b else f"{a + 1}-{b + 1}" for a, b in runs)


def _parse_steps(text: str) -> frozenset[int]:
    out: set[int] = set()
    for part in filter(None, (p.strip() for p in text.split(","))):
        lo, _, hi = part.partition("-")
        first, last = int(lo), int(hi or lo)
        if first < 1 or last < first:
            raise ValueError(f"'{part}' is not a step range (steps are numbered from 1)")
        out.update(range(first - 1, last))
    return frozenset(out)


def plan_bundles(task: Task) -> list[Bundle]:
    """The plan hierarchy's bundles: one per abstract step with more than one low-level step."""
    return [Bundle(r.start, r.stop - 1) for r in task.bundles if len(r) > 1]


def check_steps(constraints: Iterable[Constraint], n_steps: int) -> None:
    """Raise :class:`ConstraintError` when a constraint names a step the plan does not have."""
    for c in constraints:
        steps: Iterable[int]
        if isinstance(c, Assign | Forbid):
            steps = (c.step,)
        elif isinstance(c, Bundle):
            steps = (c.first, c.last)
        else:
            steps = c.steps or ()
        for s in steps:
            if not 0 <= s < n_steps:
                raise ConstraintError(f"'{c}': the plan has steps 1 to {n_steps}, not {s + 1}")


class ConstraintSet:
    """The constraints of one dialog, in the order they were said (an immutable value).

    A new :class:`Assign` or :class:`Forbid` on a step replaces what was said before about
    that step, and a new :class:`AtMost` for an agent over the same steps replaces the old
    one: people change their minds, and the newest word counts.
    """

    def __init__(self, constraints: Iterable[Constraint] = ()) -> None:
        self._items: tuple[Constraint, ...] = ()
        for c in constraints:
            self._items = self._with(c)

    @classmethod
    def for_task(cls, task: Task, *, hierarchy: bool = True) -> ConstraintSet:
        """The plan's own bundles (none when ``hierarchy`` is off)."""
        return cls(plan_bundles(task) if hierarchy else ())

    def __iter__(self) -> Iterator[Constraint]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __repr__(self) -> str:
        return f"ConstraintSet([{', '.join(map(str, self._items))}])"

    def add(self, constraint: Constraint) -> ConstraintSet:
        out = ConstraintSet()
        out._items = self._with(constraint)
        return out

    def untie(self, steps: Iterable[int]) -> ConstraintSet:
        """Remove the bundles that contain any of ``steps`` (a split was agreed)."""
        wanted = set(steps)
        out = ConstraintSet()
        out._items = tuple(
            c for c in self._items if not (isinstance(c, Bundle) and wanted & set(c.steps))
        )
        return out

    def _with(self, new: Constraint) -> tuple[Constraint, ...]:
        def superseded(old: Constraint) -> bool:
            if old.hard:
                return False
            if isinstance(new, Assign | Forbid) and isinstance(old, Assign | Forbid):
                return old.step == new.step
            if isinstance(new, AtMost) and isinstance(old, AtMost):
                return (old.agent, old.steps) == (new.agent, new.steps)
            return False

        return (*(c for c in self._items if not superseded(c)), new)


@dataclass(frozen=True)
class Budget:
    """An :class:`AtMost` compiled for the solver: ``count`` of the steps in ``scope``."""

    agent: Agent
    count: int
    scope: np.ndarray  # (T,) bool over the remaining steps


@dataclass(frozen=True)
class Compiled:
    """Constraints over the remaining ``T`` steps, in the form the solvers use.

    Attributes:
        allowed: ``(T, 2)`` booleans: may step ``t`` go to the robot (column 0), the human (1).
        same_as_prev: ``(T,)`` booleans: step ``t`` must go to whoever did step ``t - 1``
            (for ``t = 0``, whoever did the last completed step).
        budgets: The cardinality limits.
    """

    allowed: np.ndarray
    same_as_prev: np.ndarray
    budgets: tuple[Budget, ...]

    def satisfied(self, allocation: Sequence[Agent], last_doer: Agent | None = None) -> bool:
        """Whether ``allocation`` of the remaining steps meets every constraint."""
        previous = last_doer
        for t, agent in enumerate(allocation):
            if not self.allowed[t, _COLUMN[agent]]:
                return False
            if self.same_as_prev[t] and agent is not previous:
                return False
            previous = agent
        for b in self.budgets:
            used = sum(1 for t, a in enumerate(allocation) if a is b.agent and b.scope[t])
            if used > b.count:
                return False
        return True

    def reduced(self, last_doer: Agent | None = None) -> Compiled | None:
        """An equivalent set that is cheaper to solve, or ``None`` when none is satisfiable.

        Equivalent means :meth:`satisfied` agrees on every allocation (given ``last_doer``).
        A step tied to the previous one shares what that one may do (so a bundle holding a
        step the robot cannot do goes to the human whole). A budget does not count the
        steps that must go to its agent: they come off its count, so a limit such as "the
        steps that fall to me anyway plus 3" becomes "3 of the others". A budget that can no
        longer bind is dropped, and one with nothing left forbids its agent the rest of its
        scope. Each budget left is an axis of the exact solver's tables, of size count + 1.
        """
        same = self.same_as_prev
        if same.size == 0:
            return self
        # Who may do each step, as bits (1 the robot, 2 the human); a group is a step and
        # the steps tied to it.
        code = self.allowed @ _BITS
        new = ~same
        group = new.cumsum()
        if same[0]:  # the first group is tied to whoever did the last completed step
            if last_doer is None:
                return None
            code[group == 0] &= _BITS[_COLUMN[last_doer]]
            starts = np.concatenate(([True], new[1:])).nonzero()[0]
        else:
            group -= 1
            starts = new.nonzero()[0]
        budgets = list(self.budgets)
        while True:
            code = np.bitwise_and.reduceat(code, starts)[group]
            if not code.all():
                return None
            if not budgets:
                return Compiled((code[:, None] & _BITS) != 0, same, ())
            only = {Agent.ROBOT: code == 1, Agent.HUMAN: code == 2}
            free = code == 3
            kept: list[Budget] = []
            changed = False
            for b in budgets:
                count = b.count - int(np.count_nonzero(b.scope & only[b.agent]))
                scope = b.scope & free
                if count < 0:
                    return None
                if count == 0:
                    code[scope] &= 3 - _BITS[_COLUMN[b.agent]]
                    changed = changed or bool(scope.any())
                elif count < np.count_nonzero(scope):
                    kept.append(Budget(b.agent, count, scope))
            budgets = kept
            if not changed:
                return Compiled((code[:, None] & _BITS) != 0, same, _prune(budgets))


_COLUMN = {Agent.ROBOT: 0, Agent.HUMAN: 1}
_BITS = np.array([1, 2])


def compile_constraints(
    constraints: Iterable[Constraint],
    n_steps: int,
    first: int = 0,
    last_doer: Agent | None = None,
    *,
    onto: Compiled | None = None,
) -> Compiled:
    """Compile constraints on plan steps ``first .. n_steps - 1`` for the solvers.

    Constraints on completed steps are ignored; a bundle that straddles ``first`` binds the
    remaining steps to ``last_doer`` (who did step ``first - 1``), when known. With
    ``onto`` (compiled for the same steps), the result is that of compiling its
    constraints and then these: how a relaxation weighs one more constraint at a time.
    """
    T = n_steps - first
    if onto is None:
        allowed = np.ones((T, 2), dtype=bool)
        same = np.zeros(T, dtype=bool)
        budgets: list[Budget] = []
    else:
        allowed, same, budgets = onto.allowed.copy(), onto.same_as_prev.copy(), [*onto.budgets]
    for c in constraints:
        if isinstance(c, Assign | Forbid):
            t = c.step - first
            if 0 <= t < T:
                column = _COLUMN[c.agent]
                if isinstance(c, Assign):
                    allowed[t, 1 - column] = False
                else:
                    allowed[t, column] = False
        elif isinstance(c, Bundle):
            lo = max(c.first + 1, first if last_doer is not None else first + 1)
            for s in range(lo, c.last + 1):
                if 0 <= s - first < T:
                    same[s - first] = True
        else:
            scope = np.zeros(T, dtype=bool)
            for s in range(first, n_steps) if c.steps is None else c.steps:
                if 0 <= s - first < T:
                    scope[s - first] = True
            count = min(c.count, int(scope.sum()))
            if count < scope.sum():  # otherwise it cannot bind
                budgets.append(Budget(c.agent, count, scope))
    return Compiled(allowed, same, _prune(budgets))


def _prune(budgets: list[Budget]) -> tuple[Budget, ...]:
    """Drop budgets that another implies: same agent, no wider scope, no smaller count.

    Each budget left multiplies the exact solver's state space by its count + 1.
    """

    def implies(o: Budget, b: Budget) -> bool:
        return o.agent is b.agent and o.count <= b.count and not np.any(b.scope & ~o.scope)

    kept: list[Budget] = []
    for i, b in enumerate(budgets):
        # Of two identical budgets (each implying the other) keep the first.
        if not any(
            implies(o, b) and (j < i or not implies(b, o)) for j, o in enumerate(budgets) if j != i
        ):
            kept.append(b)
    return tuple(kept)
