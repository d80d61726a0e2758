"""A task: rooms, furniture, objects, the plan hierarchy and each step's costs.

These pydantic models are both the schema of task files (see ``docs/tasks.md``) and the
in-memory task. They check each field on its own; :mod:`micobot.taskfile` loads files and
checks what fields say about each other (references, containment, the plan's
preconditions).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cached_property
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, model_serializer, model_validator
from pydantic_core import PydanticCustomError

Name = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$", max_length=64)]
"""An identifier: lower case letters, digits and underscores, starting with a letter."""

# Bounds that keep a valid file cheap to lay out and meaningful to simulate: a 3 KB file
# with a 3,000 m room once took `tasks validate` past 150 s and 10 GB (the grid has a cell
# every 0.5 m), and `duration_s: 1e308` gave episodes that "succeeded" in 1e308 s.
MAX_COORDINATE_M = 1_000.0
"""The farthest a point may be from the origin along either axis."""
MAX_SIZE_M = 100.0
"""The largest side of a room or a piece of furniture."""
MAX_SECONDS = 86_400.0
"""The longest duration anywhere in a task (a day)."""
MAX_SPEED_M_S = 10.0
"""The fastest walking or driving speed."""
MAX_ALPHA = 1_000.0
"""The largest human-effort factor (the paper uses 10 and 0.3)."""
MAX_VERSION = 1_000_000

Coordinate = Annotated[float, Field(ge=-MAX_COORDINATE_M, le=MAX_COORDINATE_M, allow_inf_nan=False)]
Point = tuple[Coordinate, Coordinate]
"""A position in metres, ``[x, y]``."""

Seconds = Annotated[float, Field(ge=0.0, le=MAX_SECONDS, allow_inf_nan=False)]
PositiveSeconds = Annotated[float, Field(gt=0.0, le=MAX_SECONDS, allow_inf_nan=False)]
Metres = Annotated[float, Field(gt=0.0, le=MAX_SIZE_M, allow_inf_nan=False)]
Speed = Annotated[float, Field(gt=0.0, le=MAX_SPEED_M_S, allow_inf_nan=False)]

_PRIMITIVE = re.compile(r"^\s*([A-Za-z_]\w*)\s*\((.*)\)\s*$", re.DOTALL)
_ARG = re.compile(r"^[a-z][a-z0-9_]*$")


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class Primitive(_Model):
    """A skill with its arguments, written ``skill(arg, ...)`` in task files."""

    skill: str
    args: tuple[str, ...]

    @model_validator(mode="before")
    @classmethod
    def _parse(cls, value: Any) -> Any:
        if not isinstance(value, str):
            return value
        match = _PRIMITIVE.match(value)
        if match is None:
            raise PydanticCustomError(
                "primitive_syntax",
                "'{text}' is not a primitive",
                {"text": value, "fix": "write skill(arg, ...), e.g. pickplace(bowl, coffee_table)"},
            )
        skill, inner = match.group(1), match.group(2).strip()
        args = tuple(a.strip() for a in inner.split(",")) if inner else ()
        for arg in args:
            if not _ARG.match(arg):
                raise PydanticCustomError(
                    "primitive_argument",
                    "argument '{arg}' of '{text}' is not a name",
                    {
                        "arg": arg,
                        "text": value.strip(),
                        "fix": "use the name of an object or furniture (lower case, underscores)",
                    },
                )
        return {"skill": skill, "args": args}

    @model_serializer
    def _text(self) -> str:
        return str(self)

    def __str__(self) -> str:
        return f"{self.skill}({', '.join(self.args)})"


class Room(_Model):
    """A rectangular room: ``corner`` is its lowest x and y, ``size`` its width and depth."""

    name: Name
    corner: Point
    size: tuple[Metres, Metres]

    def contains(self, point: Point, margin: float = 1e-6) -> bool:
        (x0, y0), (w, d) = self.corner, self.size
        x, y = point
        return x0 - margin <= x <= x0 + w + margin and y0 - margin <= y <= y0 + d + margin


class Door(_Model):
    """A doorway between two rooms, at a point on the wall they share."""

    rooms: tuple[Name, Name]
    position: Point


class Furniture(_Model):
    """A fixed piece of furniture; ``position`` is its centre, ``size`` its footprint."""

    name: Name
    room: Name
    position: Point
    size: tuple[Metres, Metres] = (1.0, 0.6)
    aliases: tuple[str, ...] = ()
    states: dict[Name, bool] = Field(default_factory=dict)
    plural: bool | None = None  # grammar: inflect reads the name when unset


class TaskObject(_Model):
    """A movable object, resting ``on`` a furniture or another object at the start."""

    name: Name
    on: Name
    aliases: tuple[str, ...] = ()
    states: dict[Name, bool] = Field(default_factory=dict)
    plural: bool | None = None  # grammar: inflect reads the name when unset


class Capability(_Model):
    """What the simulator uses for the robot on one step (and the prior Q_R).

    Attributes:
        success: The probability that one attempt succeeds (0 means the robot cannot do it).
        duration_s: The manipulation time of one attempt, travel excluded.
        recoverable: Whether a failed attempt leaves the world as it was (so the step can
            be tried again), or ends the episode (the object falls, the package spills).
        why: Why the robot cannot do it, in words it can say ("my gripper can't hold the
            scissors firmly enough to cut"); used when it explains.
    """

    success: Annotated[float, Field(ge=0.0, le=1.0)]
    duration_s: PositiveSeconds
    recoverable: bool = True
    why: Annotated[str, Field(min_length=3, max_length=200)] | None = None


class LowLevelStep(_Model):
    """One primitive of the plan, with its human cost and the robot's capability.

    ``human_s`` is the human's stationary cost: the seconds a person needs with everything
    within reach (travel is added from the geometry). ``human_s_estimated`` marks a value
    estimated by a language model rather than set by hand.
    """

    do: Primitive
    human_s: Seconds
    robot: Capability
    human_s_estimated: bool = False


class AbstractStep(_Model):
    """A step as people talk about it, made of one or more low-level steps."""

    name: Annotated[str, Field(min_length=1, max_length=200)]
    aliases: tuple[str, ...] = ()
    steps: Annotated[tuple[LowLevelStep, ...], Field(min_length=1)]


class AgentStart(_Model):
    """Where an agent starts: a furniture name or a point ``[x, y]``."""

    start: Name | Point

    @model_validator(mode="before")
    @classmethod
    def _shape(cls, value: Any) -> Any:
        start = value.get("start") if isinstance(value, dict) else None
        is_point = isinstance(start, list | tuple) and len(start) == 2
        if start is not None and not isinstance(start, str) and not is_point:
            raise PydanticCustomError(
                "agent_start",
                "start must be a furniture name or a point, not {value!r}",
                {
                    "value": start,
                    "fix": "write a furniture name (start: couch) or [x, y] in metres",
                },
            )
        return value


@dataclass(frozen=True)
class Step:
    """A low-level step in plan order.

    Attributes:
        index: 0-based position in the whole plan (users see ``index + 1``).
        abstract: 0-based index of the abstract step it belongs to.
        primitive: What is done.
        human_s: The human's stationary cost in seconds.
        robot: The robot's capability on this step.
    """

    index: int
    abstract: int
    primitive: Primitive
    human_s: float
    robot: Capability

    @property
    def number(self) -> int:
        """The 1-based step number people see."""
        return self.index + 1


class Task(_Model):
    """A collaborative household task (see ``docs/tasks.md`` for the file format)."""

    name: Name
    version: Annotated[int, Field(ge=0, le=MAX_VERSION)] = 0
    title: Annotated[str, Field(min_length=1)]
    description: str = ""
    notes: str = ""
    alpha: Annotated[float, Field(gt=0.0, le=MAX_ALPHA, allow_inf_nan=False)]
    timeout_s: PositiveSeconds
    human_speed_m_s: Speed = 1.4
    robot_speed_m_s: Speed = 0.5
    rooms: Annotated[tuple[Room, ...], Field(min_length=1)]
    doors: tuple[Door, ...] = ()
    furniture: Annotated[tuple[Furniture, ...], Field(min_length=1)]
    objects: Annotated[tuple[TaskObject, ...], Field(min_length=1)]
    human: AgentStart
    robot: AgentStart
    plan: Annotated[tuple[AbstractStep, ...], Field(min_length=1)]

    @cached_property
    def steps(self) -> tuple[Step, ...]:
        """The low-level steps in plan order."""
        out: list[Step] = []
        for a, abstract in enumerate(self.plan):
            for low in abstract.steps:
                out.append(Step(len(out), a, low.do, low.human_s, low.robot))
        return tuple(out)

    @cached_property
    def bundles(self) -> tuple[range, ...]:
        """For each abstract step, the range of its low-level step indices."""
        out, first = [], 0
        for abstract in self.plan:
            out.append(range(first, first + len(abstract.steps)))
            first += len(abstract.steps)
        return tuple(out)

    def furniture_named(self, name: str) -> Furniture | None:
        return next((f for f in self.furniture if f.name == name), None)

    def object_named(self, name: str) -> TaskObject | None:
        return next((o for o in self.objects if o.name == name), None)
