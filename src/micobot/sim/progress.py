"""The plan's progress: each low-level step's status and agent, done or planned."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum

from micobot.agent import Agent
from micobot.task import Task


class StepState(StrEnum):
    """Where a step stands: done, planned by the robot's latest allocation, or neither."""

    DONE = "done"
    PLANNED = "planned"
    OPEN = "open"


@dataclass(frozen=True)
class StepStatus:
    """One low-level step of the plan as the person sees it.

    Attributes:
        index: The step's 0-based index.
        number: Its 1-based number, as the robot says it.
        abstract: The 0-based index of its abstract step.
        abstract_name: The abstract step's name.
        primitive: The primitive, e.g. ``pickplace(bowl, coffee_table)``.
        state: Done, planned or open.
        agent: Who did it (done) or is to do it (planned); ``None`` when open.
        next: Whether it is the next step of the plan.
    """

    index: int
    number: int
    abstract: int
    abstract_name: str
    primitive: str
    state: StepState
    agent: Agent | None
    next: bool


def latest_allocation(annotations: Mapping[str, object], next_step: int) -> tuple[str, int]:
    """The robot's latest allocation (one letter per step) and the index of its first step.

    Args:
        annotations: A policy's ``annotations()`` (``allocation``, ``allocation_from``).
        next_step: The plan's next step, used when no allocation has been made yet.
    """
    first = annotations.get("allocation_from")
    start = int(first) - 1 if isinstance(first, int) else next_step
    return str(annotations.get("allocation") or ""), start


def plan_progress(
    task: Task,
    done_by: tuple[Agent | None, ...],
    next_step: int,
    allocation: str,
    allocation_from: int,
) -> tuple[StepStatus, ...]:
    """Every step's status, in plan order.

    Args:
        task: The task.
        done_by: Who did each step (``None`` for steps not done).
        next_step: The index of the next step.
        allocation: The robot's latest plan, one letter (``H``/``R``) per step from step
            index ``allocation_from`` on.
        allocation_from: The index of the allocation's first step.
    """
    planned = dict(zip(range(allocation_from, len(task.steps)), allocation, strict=False))
    rows = []
    for a, abstract in enumerate(task.plan):
        for s in task.bundles[a]:
            did = done_by[s]
            letter = planned.get(s)
            if did is not None:
                state, agent = StepState.DONE, did
            elif letter in ("H", "R"):
                state, agent = StepState.PLANNED, Agent(letter)
            else:
                state, agent = StepState.OPEN, None
            rows.append(
                StepStatus(
                    s,
                    task.steps[s].number,
                    a,
                    abstract.name,
                    str(task.steps[s].primitive),
                    state,
                    agent,
                    s == next_step,
                )
            )
    return tuple(rows)
