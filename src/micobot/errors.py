"""The error hierarchy of micobot, rooted at :class:`MicobotError`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


class MicobotError(Exception):
    """Base class of every error micobot raises on purpose."""


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a task file.

    Attributes:
        field: Where it is, as a path such as ``plan[1].steps[0].human_s``
            (empty for the file as a whole).
        message: What is wrong.
        fix: What to do about it.
        line: The 1-based line in the file, when known.
    """

    field: str
    message: str
    fix: str
    line: int | None = None

    def render(self, path: str) -> str:
        where = f"{path}:{self.line}" if self.line is not None else path
        field = f" {self.field}:" if self.field else ""
        return f"{where}:{field} {self.message}. Fix: {self.fix}"


class TaskFileError(MicobotError):
    """A task file could not be read or does not describe a valid task.

    The message names the file, the field, and what to do; every problem found is listed.
    """

    def __init__(self, path: str, problems: Sequence[Problem]) -> None:
        if not problems:
            raise ValueError("TaskFileError needs at least one problem")
        self.path = path
        self.problems = tuple(problems)
        lines = [p.render(path) for p in self.problems]
        if len(lines) > 1:
            head = f"{path}: {len(lines)} problems\n"
            super().__init__(head + "\n".join(f"  - {line}" for line in lines))
        else:
            super().__init__(lines[0])


class UnknownTaskError(MicobotError):
    """A task name is neither a built-in task nor an existing file."""


class PreconditionError(MicobotError):
    """A primitive was applied to a state that does not satisfy its preconditions.

    Attributes:
        primitive: The primitive, as written (``pickplace(bowl, coffee_table)``).
        unmet: Each unmet condition, in words.
        step: The 1-based low-level step number, when the primitive is a plan step.
    """

    def __init__(self, primitive: str, unmet: Sequence[str], step: int | None = None) -> None:
        self.primitive = primitive
        self.unmet = tuple(unmet)
        self.step = step
        where = f"step {step} {primitive}" if step is not None else primitive
        super().__init__(f"{where}: " + "; ".join(self.unmet))


class ConstraintError(MicobotError):
    """A constraint is malformed or refers to a step that does not exist."""


class InfeasibleAllocation(MicobotError):
    """No allocation satisfies the hard constraints (those that are never relaxed)."""


class LanguageModelError(MicobotError):
    """A language model gave no usable answer (the server failed, or every answer was
    invalid)."""


class EngineUnavailable(LanguageModelError):
    """The language model's server cannot be reached (or is resting after repeated
    failures): don't ask again this turn, use the offline engine."""


class AnswerError(LanguageModelError):
    """An answer does not have the required form; the message says why, for the model."""


class MalformedResponse(LanguageModelError):
    """The server's answer is not a chat completion."""


class LLMConfigError(MicobotError):
    """The language-model settings are malformed (the message names the source and field)."""


class AllocationTooLarge(MicobotError):
    """Too many cardinality constraints at once for the exact solver's state space."""


class SweepLocked(MicobotError):
    """Another process is writing the sweep's folder (see :mod:`micobot.bench.folder`)."""


class SessionError(MicobotError):
    """A browser-demo session cannot do what was asked (see :mod:`micobot.web`)."""


class UnknownSession(SessionError):
    """No live session has this id: it never existed, has ended or has expired."""


class SessionsFull(SessionError):
    """The server holds its maximum number of sessions; a new one must wait."""


class NotYourTurn(SessionError):
    """The session is not waiting for what was sent (a line, or a confirm-or-block)."""


class ProgramError(MicobotError):
    """A meta-planner's program cannot be used: its calls make no sense (an unknown step, a
    bad agent, no action), or (the subclasses) the allow-list rejected it or it faulted.
    Fault recovery (:func:`~micobot.program.metaplanner.run_with_recovery`) meets all three
    the same way."""


class ProgramRejected(ProgramError):
    """A program failed :func:`check_program`; nothing of it ran.

    Attributes:
        reason: What is wrong and, where it helps, what to write instead.
        line: The 1-based line, or ``None`` when the problem is the source as a whole.
    """

    def __init__(self, reason: str, line: int | None = None) -> None:
        self.reason = reason
        self.line = line
        super().__init__(f"line {line}: {reason}" if line is not None else reason)


class ProgramFault(ProgramError):
    """A checked program failed while running: an exception, a limit, or a dead worker.

    The calls it made before failing are discarded: a program either runs to its end or
    has no effect.

    Attributes:
        reason: What happened (``"timed out after 0.5 s"``, ``"NameError: ..."``).
        line: The program's line when it failed, when known.
    """

    def __init__(self, reason: str, line: int | None = None) -> None:
        self.reason = reason
        self.line = line
        super().__init__(f"line {line}: {reason}" if line is not None else reason)


class LayoutError(MicobotError):
    """The task's geometry cannot be laid out as a connected grid."""


class RobotQError(MicobotError):
    """A learned Q_R cannot be loaded or does not fit the task."""


class RLModelError(MicobotError):
    """A trained RL policy is missing, cannot be read, or does not fit the task."""


class ProtocolError(MicobotError):
    """A robot-protocol message is malformed or of another version (``docs/robot.md``)."""


class RobotLinkError(MicobotError):
    """The robot's driver cannot be reached, or refused the brain (``docs/robot.md``)."""


class DesignFileError(TaskFileError):
    """A study design file could not be read or does not describe a valid study (the
    message names the file, the field, its line and the fix, as for task files)."""


class StudyError(MicobotError):
    """A study request that cannot be carried out (the message says why and what to do)."""


class UnknownParticipant(StudyError):
    """No participant has this code."""


class WrongStage(StudyError):
    """A participant's request for a stage they are not at (e.g. answering trial 2's
    questionnaire during trial 1)."""


class StoreError(StudyError):
    """The study database cannot be opened, migrated or does not hold a study."""
