"""The Program API: what meta-planner code may call, and how the calls become decisions.

A :class:`Program` has the paper's two parts. Its *allocation* code adds constraints from
the dialog (``assign``, ``forbid``, ``at_most``, ``untie``); its *selection* code chooses
the robot's next action (``do_next``, ``ask``, ``propose_split``, ``explain``, ``respond``,
``wait``, ``confirm`` (check what the person meant), ``answer`` (a question)). Steps are
numbered from 1 in programs, as people and language models number them. Programs only see
plain data (:func:`selection_inputs`) and only call these functions; the sandbox records
the calls, and this module turns them into typed constraints and an action, rejecting
calls that make no sense.
"""

from __future__ import annotations

import reprlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from micobot.agent import Agent
from micobot.allocation import human_run
from micobot.constraints import Assign, AtMost, Constraint, Forbid
from micobot.errors import ProgramError
from micobot.interaction import Move
from micobot.program.sandbox import Call
from micobot.task import Task

ALLOCATION_API = ("assign", "forbid", "at_most", "untie")
SELECTION_API = (
    "do_next",
    "ask",
    "propose_split",
    "explain",
    "respond",
    "wait",
    "confirm",
    "answer",
)

MAX_AT_MOST = 4
"""The most ``at_most`` limits one allocation program may set (each multiplies the exact
solver's state space; the prompts' examples use one)."""
EXTRA_CONSTRAINTS = 8
"""Beyond one ``assign``/``forbid`` per step and agent, how many more constraints one
program may set (a program that sets more is repeating itself)."""


@dataclass(frozen=True)
class Program:
    """A meta-planner's output: allocation code and action-selection code (Python source)."""

    allocation: str
    selection: str


@dataclass(frozen=True)
class Decision:
    """The action selection code's choice.

    Attributes:
        move: What the robot does (``respond(True, ...)`` is :attr:`Move.ACCEPT`,
            ``respond(False, ...)`` :attr:`Move.REJECT`).
        robot_steps: 0-based steps the robot takes on (a split, an acceptance).
        human_steps: 0-based steps asked of the human (ask, split, explain), or refused by
            the robot (reject).
    """

    move: Move
    robot_steps: tuple[int, ...] = ()
    human_steps: tuple[int, ...] = ()
    parts: tuple[Decision, ...] = ()  # a reply to each part of a compound line, in order

    @classmethod
    def replies(cls, parts: Sequence[Decision]) -> Decision:
        """One reply made of ``parts`` (each a ``respond``): it takes on the steps the
        accepting parts take, and refuses the steps the refusing parts refuse. A reply that
        refuses anything is a refusal ("I'm happy to place the scissors on the coffee
        table. However, I'm not able to open the package": the paper's Appendix B)."""
        robot = tuple(s for p in parts if p.move is Move.ACCEPT for s in p.robot_steps)
        refused = tuple(s for p in parts if p.move is Move.REJECT for s in p.human_steps)
        move = Move.REJECT if refused else Move.ACCEPT
        return cls(move, robot, refused, tuple(parts))

    @property
    def accept(self) -> bool | None:
        """For a response: whether the robot takes the person's request up."""
        return self.move.spec.accept


@dataclass(frozen=True)
class Untie:
    """The allocation code's request to untie the bundle of an abstract step (0-based)."""

    abstract: int


def constraints_from_calls(
    calls: Sequence[Call], task: Task, said_at: int
) -> tuple[list[Constraint], list[Untie]]:
    """Typed constraints and untie requests from the allocation code's calls.

    Every value is checked and bounded here, before the host uses it: at most
    :data:`MAX_AT_MOST` limits and ``2 * steps + EXTRA_CONSTRAINTS`` constraints, counts
    no larger than the plan.

    Raises:
        ProgramError: naming the call, for a step, agent or count that does not exist, or
            for more constraints than the limits above.
    """
    n = len(task.steps)
    constraints: list[Constraint] = []
    unties: list[Untie] = []
    most = 2 * n + EXTRA_CONSTRAINTS
    if len(calls) > most + len(task.plan):
        raise ProgramError(
            f"the allocation code made {len(calls)} calls; at most {most + len(task.plan)} "
            "make sense for this task (one per constraint the person's words set)"
        )
    for call in calls:
        if call.name in ("assign", "forbid"):
            _arity(call, 2)
            step, agent = _step(call, call.args[0], n), _agent(call, call.args[1])
            kind = Assign if call.name == "assign" else Forbid
            constraints.append(kind(step, agent, said_at))
        elif call.name == "at_most":
            if len(call.args) not in (2, 3):
                raise ProgramError(f"{_show(call)}: at_most(agent, k) or at_most(agent, k, steps)")
            agent, k = _agent(call, call.args[0]), call.args[1]
            if not isinstance(k, int) or isinstance(k, bool) or not 0 <= k <= n:
                raise ProgramError(f"{_show(call)}: k must be a whole number from 0 to {n}")
            if sum(isinstance(c, AtMost) for c in constraints) >= MAX_AT_MOST:
                raise ProgramError(
                    f"{_show(call)}: at most {MAX_AT_MOST} 'at_most' limits in one program"
                )
            steps = call.args[2] if len(call.args) == 3 else None
            scope = None if steps is None else frozenset(_steps(call, steps, n))
            constraints.append(AtMost(agent, k, scope, said_at))
        elif call.name == "untie":
            _arity(call, 1)
            a = call.args[0]
            if not isinstance(a, int) or isinstance(a, bool) or not 1 <= a <= len(task.plan):
                raise ProgramError(f"{_show(call)}: abstract steps are 1 to {len(task.plan)}")
            unties.append(Untie(a - 1))
        else:
            raise ProgramError(
                f"{_show(call)}: allocation code may call {', '.join(ALLOCATION_API)}"
            )
    if len(constraints) > most:
        raise ProgramError(
            f"the allocation code set {len(constraints)} constraints; at most {most} make "
            "sense for this task"
        )
    return constraints, unties


def decision_from_calls(calls: Sequence[Call], task: Task) -> Decision:
    """The action from the selection code's calls: exactly one action call.

    Raises:
        ProgramError: when there is no action, more than one, or a bad argument.
    """
    actions = [c for c in calls if c.name in SELECTION_API]
    if len(actions) == len(calls) > 1 and all(c.name == "respond" for c in calls):
        # a reply to each part: "sure, I'll bring the cutlery; I can't fold the napkins"
        return Decision.replies([decision_from_calls([c], task) for c in calls])
    if len(actions) != 1 or len(calls) != 1:
        names = ", ".join(SELECTION_API)
        raise ProgramError(
            f"selection code must call exactly one of {names} (or respond once per part "
            f"of what the person said), made {len(calls)} calls"
        )
    call, n = actions[0], len(task.steps)
    if call.name in ("do_next", "wait"):
        _arity(call, 0)
        return Decision(Move(call.name))
    if call.name in ("ask", "explain", "confirm", "answer"):
        _arity(call, 1)
        steps = tuple(_steps(call, call.args[0], n, nonempty=True))
        return Decision(Move(call.name), human_steps=steps)
    if call.name == "propose_split":
        _arity(call, 2)
        robot = tuple(_steps(call, call.args[0], n, nonempty=True))
        human = tuple(_steps(call, call.args[1], n, nonempty=True))
        if set(robot) & set(human):
            raise ProgramError(f"{_show(call)}: a step cannot go to both")
        return Decision(Move.PROPOSE_SPLIT, robot, human)
    _arity(call, 2)  # respond(accept, steps)
    accept = call.args[0]
    if not isinstance(accept, bool):
        raise ProgramError(f"{_show(call)}: respond(accept, steps) needs True or False")
    steps = tuple(_steps(call, call.args[1], n))
    return Decision(Move.ACCEPT, steps) if accept else Decision(Move.REJECT, human_steps=steps)


def selection_inputs(
    *,
    task: Task,
    next_step: int,
    allocation: Sequence[Agent],
    infeasible: Sequence[int],
    heard: dict[str, Any] | None,
    pending: Sequence[int],
    refused: Sequence[int],
    explained: Sequence[int],
    relaxed: Sequence[str],
    p_help: float,
    initiative: str,
    hierarchy: bool,
    split_offered: bool,
    last_request: Sequence[int] = (),
    repeats: int = 0,
    promised: Sequence[int] = (),
) -> dict[str, Any]:
    """The plain data a selection program reads (steps 1-based).

    ``promised`` is the steps not yet done that the person's own words gave them (they
    accepted, volunteered or proposed them): a request need not ask for them again.

    ``last_request`` is the steps of the robot's last request and ``repeats`` how many
    times running it has been made again with nothing new since (no step done, no answer
    but a refusal or silence).

    ``allocation`` covers the remaining steps; ``human_run`` is the human's run of steps
    from the next one, within its abstract step when the hierarchy is on, and
    ``bundle_robot_can`` those of the current abstract step the robot can do.
    """
    remaining = list(range(next_step, len(task.steps)))
    abstract = task.steps[next_step].abstract if remaining else 0
    bundle = list(task.bundles[abstract]) if hierarchy else [next_step]
    run = human_run(task, allocation, next_step, hierarchy=hierarchy) if remaining else ()
    cannot = set(infeasible)
    return {
        "next_step": next_step + 1,
        "allocation": [a.value for a in allocation],
        "infeasible": [s + 1 for s in sorted(cannot)],
        "heard": heard,
        "pending": [s + 1 for s in pending],
        "refused": [s + 1 for s in refused],
        "explained": [s + 1 for s in explained],
        "relaxed": list(relaxed),
        "p_help": round(p_help, 4),
        "initiative": initiative,
        "split_offered": split_offered,
        "last_request": [s + 1 for s in last_request],
        "repeats": repeats,
        "promised": [s + 1 for s in sorted(set(promised)) if s >= next_step],
        "human_run": [s + 1 for s in run],
        "bundle": [s + 1 for s in bundle if s >= next_step],
        "bundle_robot_can": [s + 1 for s in bundle if s >= next_step and s not in cannot],
        "bundle_robot_cannot": [s + 1 for s in bundle if s >= next_step and s in cannot],
    }


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 3, 8, 8, 4
_REPR.maxstring, _REPR.maxother = 40, 40


def _brief(value: Any) -> str:
    """A short ``repr`` of a program's value that cannot fail (a 16,385-digit int cannot be
    written in decimal under Python's default limit, and need not be)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"<a {value.bit_length()}-bit number>"
    if isinstance(value, list | tuple | dict) and _has_huge_int(value, 4):
        return f"<a {type(value).__name__} holding a huge number>"
    try:
        return _REPR.repr(value)
    except Exception:  # only a message is at stake
        return f"<a {type(value).__name__}>"


def _has_huge_int(value: Any, depth: int) -> bool:
    if isinstance(value, int) and not isinstance(value, bool):
        return value.bit_length() > 64
    if depth and isinstance(value, list | tuple):
        return any(_has_huge_int(v, depth - 1) for v in value[:16])
    if depth and isinstance(value, dict):
        return any(_has_huge_int(v, depth - 1) for v in [*value, *value.values()][:16])
    return False


def _show(call: Call) -> str:
    return f"{call.name}({', '.join(map(_brief, call.args))})"


def _arity(call: Call, n: int) -> None:
    if len(call.args) != n:
        raise ProgramError(f"{_show(call)}: {call.name} takes {n} argument(s)")


def _step(call: Call, value: Any, n: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or not 1 <= value <= n:
        raise ProgramError(f"{_show(call)}: steps are whole numbers from 1 to {n}")
    return value - 1


def _steps(call: Call, value: Any, n: int, *, nonempty: bool = False) -> list[int]:
    if isinstance(value, int) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, list | tuple):
        raise ProgramError(f"{_show(call)}: steps must be a list of step numbers")
    steps = sorted({_step(call, v, n) for v in value})
    if nonempty and not steps:
        raise ProgramError(f"{_show(call)}: name at least one step")
    return steps


def _agent(call: Call, value: Any) -> Agent:
    try:
        return Agent.parse(str(value))
    except ValueError:
        raise ProgramError(f"{_show(call)}: the agent is 'R' (robot) or 'H' (human)") from None
