"""micobot: mixed-initiative human-robot task allocation through dialog (MICoBot).

The public surface: tasks and their files, the forward model, Q-functions, constraints
and the allocator of Eq. 1.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from micobot._lazy import lazy_exports

if TYPE_CHECKING:
    from micobot.agent import Agent
    from micobot.allocation import (
        AllocationProblem,
        Allocator,
        Plan,
        PlannedStep,
        Solution,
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
    from micobot.errors import (
        ConstraintError,
        InfeasibleAllocation,
        MicobotError,
        PreconditionError,
        TaskFileError,
        UnknownTaskError,
    )
    from micobot.qfunctions import HumanQ, PriorRobotQ, QFunction, q_value
    from micobot.skills import DEFAULT_SKILLS, Skill, SkillLibrary
    from micobot.task import Primitive, Step, Task
    from micobot.taskfile import builtin_tasks, load_task, parse_task
    from micobot.world import World, WorldState

__version__ = "0.1.0.dev0"

__all__ = [
    "DEFAULT_SKILLS",
    "Agent",
    "AllocationProblem",
    "Allocator",
    "Assign",
    "AtMost",
    "Bundle",
    "Constraint",
    "ConstraintError",
    "ConstraintSet",
    "Forbid",
    "HumanQ",
    "InfeasibleAllocation",
    "MicobotError",
    "Plan",
    "PlannedStep",
    "PreconditionError",
    "Primitive",
    "PriorRobotQ",
    "QFunction",
    "Skill",
    "SkillLibrary",
    "Solution",
    "Step",
    "Task",
    "TaskFileError",
    "UnknownTaskError",
    "World",
    "WorldState",
    "__version__",
    "builtin_tasks",
    "compile_constraints",
    "load_task",
    "parse_constraint",
    "parse_task",
    "q_value",
    "solve_brute",
    "solve_dp",
    "solve_relaxed",
]

# Where each name above is defined, imported on first use (PEP 562): a process that needs one
# corner of the package, such as the sandbox's worker, then loads no numpy, pydantic or yaml.
_EXPORTS: dict[str, tuple[str, ...]] = {
    "micobot.agent": ("Agent",),
    "micobot.allocation": (
        "AllocationProblem",
        "Allocator",
        "Plan",
        "PlannedStep",
        "Solution",
        "solve_brute",
        "solve_dp",
        "solve_relaxed",
    ),
    "micobot.constraints": (
        "Assign",
        "AtMost",
        "Bundle",
        "Constraint",
        "ConstraintSet",
        "Forbid",
        "compile_constraints",
        "parse_constraint",
    ),
    "micobot.errors": (
        "ConstraintError",
        "InfeasibleAllocation",
        "MicobotError",
        "PreconditionError",
        "TaskFileError",
        "UnknownTaskError",
    ),
    "micobot.qfunctions": ("HumanQ", "PriorRobotQ", "QFunction", "q_value"),
    "micobot.skills": ("DEFAULT_SKILLS", "Skill", "SkillLibrary"),
    "micobot.task": ("Primitive", "Step", "Task"),
    "micobot.taskfile": ("builtin_tasks", "load_task", "parse_task"),
    "micobot.world": ("World", "WorldState"),
}
if not TYPE_CHECKING:  # hidden from type checkers, which would otherwise accept any name
    __getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
