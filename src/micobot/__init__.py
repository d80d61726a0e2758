"""micobot: mixed-initiative human-robot task allocation through dialog (MICoBot).

The public surface: tasks and their files, the forward model, Q-functions, constraints
and the allocator of Eq. 1.
"""

from __future__ import annotations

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
