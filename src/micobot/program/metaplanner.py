"""L1, the meta-planner: it writes each turn's Program, and recovers from faulty ones.

The offline meta-planner writes the allocation code from the parse of what the human just
said (``assign``/``forbid``/``untie`` calls), and the action-selection code from its
versioned strategy (``program/offline.yaml``). A language-model meta-planner writes both
from a prompt and plugs into the same :class:`MetaPlanner` protocol.

Fault recovery (paper, Appendix "Fault Recovery"): a program that the sandbox rejects or
that faults is re-queried up to 2 times; then the newest human utterance is ignored for 2
more tries; then a fall-back meta-planner (the offline one, behind a language model)
writes the turn's program; then the last good program is kept. A language model whose
server is down skips the re-queries. Every fault is counted.

The host's code that consumes a program (turning its calls into constraints, solving
Eq. 1 under them, reading its decision) is part of the trust boundary: any exception it
raises while consuming a program, not only a :class:`MicobotError`, is a counted fault
that recovery meets like any other. A bug in that code still shows, in the fault log, by
its exception's name.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field, replace
from functools import cache
from typing import Any, Protocol, TypeVar

from micobot.dialog.acts import HumanAct
from micobot.dialog.understanding import Parse
from micobot.errors import EngineUnavailable, MicobotError, ProgramError, ProgramFault
from micobot.program.api import Program
from micobot.program.sandbox import Call
from micobot.task import Task
from micobot.world import WorldState
from micobot.yamldata import package_yaml

T = TypeVar("T")


class ProgramRunner(Protocol):
    """Runs a program in isolation and returns the API calls it made (the sandbox)."""

    def run(self, source: str, inputs: Mapping[str, Any], api: Collection[str]) -> list[Call]: ...


@dataclass(frozen=True)
class Context:
    """What the meta-planner knows when it writes a turn's program."""

    task: Task
    heard: Parse | None
    pending: tuple[int, ...]  # steps (0-based) asked of the human, if a request is pending
    proposal: tuple[tuple[int, ...], tuple[int, ...]] | None  # the robot's pending split (R, H)
    text: str | None = None  # the words the human said (``heard`` is their parse)
    next_step: int = 0  # the first step (0-based) not yet done
    state: WorldState | None = None  # the symbolic state now


class MetaPlanner(Protocol):
    def write(self, context: Context, *, feedback: str | None = None) -> Program:
        """This turn's program; ``feedback`` says why the previous attempt failed."""
        ...


@cache
def offline_strategy() -> str:
    data = package_yaml("micobot.program", "offline.yaml")
    return str(data["selection"])


class OfflineMetaPlanner:
    """Writes programs from the parse, without a language model."""

    def write(self, context: Context, *, feedback: str | None = None) -> Program:
        lines: list[str] = []
        heard, task = context.heard, context.task
        if heard is not None:
            if heard.act is HumanAct.PROPOSE_SPLIT or (
                heard.act is HumanAct.ACCEPT and context.proposal is not None
            ):
                robot, human = (
                    (heard.robot_steps, heard.human_steps)
                    if heard.act is HumanAct.PROPOSE_SPLIT
                    else context.proposal or ((), ())
                )
                for a in sorted({task.steps[s].abstract for s in (*robot, *human)}):
                    lines.append(f"untie({a + 1})")
                lines += [f'assign({s + 1}, "R")' for s in robot]
                lines += [f'assign({s + 1}, "H")' for s in human]
            elif heard.act in (HumanAct.VOLUNTEER, HumanAct.ACCEPT):
                # Agreeing to only part of an abstract step splits it: its other steps go
                # to whoever Eq. 1 says, not to the person by the bundle (who might then be
                # asked, again and again, for a step they never agreed to).
                for a in sorted({task.steps[s].abstract for s in heard.human_steps}):
                    agreed = {s for s in heard.human_steps if task.steps[s].abstract == a}
                    if agreed != set(task.bundles[a]):
                        lines.append(f"untie({a + 1})")
                lines += [f'assign({s + 1}, "H")' for s in heard.human_steps]
            elif heard.act is HumanAct.REQUEST_ROBOT:
                lines += [f'assign({s + 1}, "R")' for s in heard.robot_steps]
            elif heard.act is HumanAct.REJECT:
                # "No, that's your job": not the human, where anyone else can (the newest
                # constraint is relaxed for a step only the human can do).
                refused = (*heard.human_steps, *heard.robot_steps)  # "you do it": handed back
                lines += [f'forbid({s + 1}, "H")' for s in refused]
        return Program("\n".join(lines) + "\n", offline_strategy())


@dataclass
class FaultLog:
    """Faults met while running programs (logged and counted in the summary)."""

    faults: int = 0
    messages: list[str] = field(default_factory=list)

    def add(self, message: str) -> None:
        self.faults += 1
        self.messages.append(message)

    def note(self, message: str) -> None:
        """Log what recovery did, without counting a fault."""
        self.messages.append(message)


def run_with_recovery(
    meta: MetaPlanner,
    context: Context,
    run_program: Callable[[Program], T],
    last_good: Program | None,
    log: FaultLog,
    *,
    fallback: MetaPlanner | None = None,
) -> tuple[Program, T]:
    """Write and run a program with the paper's fault recovery.

    ``run_program(program)`` runs both parts and returns their result, raising
    :class:`MicobotError` on a fault. Tries: the context as it is (1 + 2 re-queries), then
    without the newest utterance (2 more), then ``fallback`` on the whole context, then
    ``last_good``. :class:`EngineUnavailable` (the language model's server is down) skips
    straight to ``fallback``.

    Raises:
        MicobotError: when every try and the last good program fail.
    """
    feedback: str | None = None
    quiet = replace(context, heard=None, text=None)
    for attempt, ctx in enumerate([context] * 3 + [quiet] * 2):
        try:
            program = meta.write(ctx, feedback=feedback)
            return program, run_program(program)
        except EngineUnavailable as exc:
            log.add(f"try {attempt + 1}: {exc}")
            break
        except MicobotError as exc:
            feedback = str(exc)
            log.add(f"try {attempt + 1}: {feedback}")
        except Exception as exc:  # the host choked on a program's output: a fault too
            feedback = host_fault(exc)
            log.add(f"try {attempt + 1}: {feedback}")
    if fallback is not None:
        try:
            program = fallback.write(context)
            result = run_program(program)
        except MicobotError as exc:
            log.add(f"fall-back meta-planner: {exc}")
        except Exception as exc:
            log.add(f"fall-back meta-planner: {host_fault(exc)}")
        else:
            log.note("fell back to the offline meta-planner for this turn")
            return program, result
    if last_good is not None:
        try:
            return last_good, run_program(last_good)
        except MicobotError as exc:
            log.add(f"last good program: {exc}")
            raise
        except Exception as exc:
            reason = host_fault(exc)
            log.add(f"last good program: {reason}")
            raise ProgramFault(reason) from exc
    raise ProgramError("no program ran and none ran before")


def host_fault(exc: Exception) -> str:
    """A fault message for an exception the host raised while consuming a program."""
    try:
        detail = str(exc)[:200]
    except Exception:  # only a message is at stake
        detail = ""
    return f"the program's output could not be used ({type(exc).__name__}: {detail})"
