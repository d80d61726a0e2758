"""A study's design file: tasks, conditions, order scheme, instructions and questionnaire.

A design is YAML, read and validated the way task files are (:mod:`micobot.taskfile`):
every problem names the file, the field, its line and the fix. :func:`assign` turns a
participant's number into their task and the order of the conditions (a balanced Latin
square, or balanced random permutations), so the counterbalancing is a pure function of the
design and the participant's number, recomputable from the database.
"""

from __future__ import annotations

import hashlib
import itertools
from dataclasses import dataclass, replace
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from micobot.engines import EngineChoice
from micobot.errors import DesignFileError, MicobotError, Problem
from micobot.methods import METHODS
from micobot.people.zoo import check_families
from micobot.task import Task
from micobot.taskfile import builtin_tasks, read_yaml, schema_problems

Name = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[a-z][a-z0-9_-]*$")]


class OrderScheme(StrEnum):
    """How the conditions' order is counterbalanced across participants."""

    LATIN_SQUARE = "latin_square"  # a balanced (Williams) Latin square's rows, in turn
    BALANCED_RANDOM = "balanced_random"  # every permutation once per block, block shuffled


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Condition(_Model):
    """One condition: a method (any of :data:`micobot.methods.METHODS`) and its engines.

    Attributes:
        name: The condition's label in the data and the analysis (never shown to a
            participant, who sees "the first robot" and "the second robot").
        method: The method's name.
        engine: The language engines, as ``micobot bench``'s labels: ``offline``, ``llm``
            or ``nlu=llm,nlg=llm``. The meta-planner stays offline on the server.
    """

    name: Name
    method: str
    engine: str = "offline"

    @field_validator("method")
    @classmethod
    def _known_method(cls, method: str) -> str:
        if method not in METHODS:
            raise ValueError(f"unknown method '{method}': use one of {', '.join(METHODS)}")
        return method

    @field_validator("engine")
    @classmethod
    def _known_engine(cls, engine: str) -> str:
        choice = EngineChoice.from_label(engine)  # ValueError names the part or engine
        if choice.meta.value != "offline":
            raise ValueError("the study keeps the meta-planner offline: drop `meta=llm`")
        return engine

    @property
    def engines(self) -> EngineChoice:
        return EngineChoice.from_label(self.engine)

    @property
    def needs_llm(self) -> bool:
        return METHODS[self.method].needs_llm or self.engines.uses_llm


class LikertItem(_Model):
    """A 5-point Likert item asked after each trial (1 = ``low``, 5 = ``high``)."""

    id: Name
    text: Annotated[str, Field(min_length=1, max_length=300)]
    low: str = "strongly disagree"
    high: str = "strongly agree"


class Simulation(_Model):
    """How ``micobot study simulate`` makes its participants.

    Attributes:
        people: The family of simulated people (:data:`micobot.people.FAMILIES`).
        p_help: The range each participant's hidden helpfulness is drawn from, uniformly.
        negative_mood: The share of participants in a negative mood.
    """

    people: str = "calibrated"
    p_help: tuple[float, float] = (0.3, 0.95)
    negative_mood: Annotated[float, Field(ge=0.0, le=1.0)] = 0.25

    @field_validator("people")
    @classmethod
    def _family(cls, people: str) -> str:
        check_families([people])
        return people

    @field_validator("p_help")
    @classmethod
    def _range(cls, bounds: tuple[float, float]) -> tuple[float, float]:
        low, high = bounds
        if not 0.0 <= low <= high <= 1.0:
            raise ValueError(f"p_help must be [low, high] with 0 <= low <= high <= 1, got {bounds}")
        return bounds


DEFAULT_CONSENT = (
    "This is a research study of how people and robots share household tasks by talking. "
    "You will do the same kind of task twice with a robot in a simulated apartment, typing "
    "what you would say to it, and answer a few questions after each trial. What you type "
    "and your answers are stored under a random participant code, never with your name. "
    "You may stop at any time by closing the page; what you answered so far is kept "
    "and marked as incomplete."
)

DEFAULT_INSTRUCTIONS: tuple[str, ...] = (
    # The paper's Appendix list (User Study Details), for a simulated apartment: the
    # bracketed experimenter actions, the headset and the physical couch are gone.
    "Thank you so much for taking part in our user study! You may voluntarily opt out of "
    "the study at any time.",
    "You are working with the robot to perform the task: {title}. {description} You and "
    "the robot operate on a shared understanding of the plan. Its high-level steps are: "
    "{plan}.",
    "Our goal is to simulate a home robot setting, where the human (you) is relatively busy "
    "with your own tasks, and once in a while you provide physical assistance and talk to "
    "the robot. So you are free to do other work during each trial.",
    "Once the robot asks you to do a step, and you accept, you must finish that step "
    "successfully (in this simulation your steps are done for you once you agree).",
    "We will perform {trials} trials, each of a different method.",
    "Both you and the robot can do a subset of the steps in the plan. You will communicate "
    "with the robot to determine who does what steps.",
    "For safety, an experimenter gate-keeps each of the robot's physical actions: they are "
    "generated by the robot itself, but the experimenter can allow each one to be executed "
    "or block it.",
    "Steps are done in sequential order; the system doesn't support parallelization "
    "(agents working simultaneously).",
    "The systems today can handle different kinds of dialog. (1) refusal/acceptance, "
    '(2) task allocation, such as ("Could you pour the package in the plate later?" Or: '
    '"I can pour the package onto the plate later."), (3) silence: you don\'t need to '
    "respond to the robot every time (send an empty line), and (4) a proposal to split up "
    'adjacent steps, such as "Please bring me the drill so that I can put on the wheels." '
    "You may engage in any of these types of dialog, and the robot may also engage in "
    "them when communicating to you.",
    "Sometimes trials may end prematurely.",
)

DEFAULT_QUESTIONNAIRE: tuple[LikertItem, ...] = (
    # The four items of the paper's Table III and Fig. 6.
    LikertItem(id="satisfaction", text="Overall, I was satisfied working with this robot."),
    LikertItem(id="communication", text="The robot communicated well with me."),
    LikertItem(id="help_amount", text="The robot asked me for a suitable amount of help."),
    LikertItem(id="limitations", text="The robot was aware of its own limitations."),
)


class Design(_Model):
    """A study design (see docs/study.md for every field).

    Attributes:
        name: The study's name.
        version: Bump it when the design changes during a study.
        tasks: Built-in task names; participant ``i`` plays ``tasks[i % len(tasks)]``.
        conditions: Two or more conditions; each participant meets each of them
            ``repeats`` times, in the order the scheme gives.
        repeats: Trials per condition per participant.
        order: The counterbalancing scheme.
        seed: Seeds the balanced-random order and every trial's episode.
        operator_gate: Each physical robot action waits for the experimenter.
        consent: The consent screen's text.
        instructions: Paragraphs shown before each trial; ``{title}``, ``{description}``,
            ``{plan}`` and ``{trials}`` are filled in.
        questionnaire: The Likert items asked after each trial.
        preference: The blind A/B question asked at the end (two trials only).
        simulation: How simulated participants are made.
    """

    name: Name
    version: Annotated[int, Field(ge=1)] = 1
    title: str = ""
    tasks: Annotated[tuple[str, ...], Field(min_length=1)]
    conditions: Annotated[tuple[Condition, ...], Field(min_length=2, max_length=6)]
    repeats: Annotated[int, Field(ge=1, le=5)] = 1
    order: OrderScheme = OrderScheme.LATIN_SQUARE
    seed: Annotated[int, Field(ge=0, le=2**31 - 1)] = 0
    operator_gate: bool = True
    consent: Annotated[str, Field(min_length=1)] = DEFAULT_CONSENT
    instructions: Annotated[tuple[str, ...], Field(min_length=1)] = DEFAULT_INSTRUCTIONS
    questionnaire: Annotated[tuple[LikertItem, ...], Field(min_length=1)] = DEFAULT_QUESTIONNAIRE
    preference: str | None = "Which robot would you rather work with again?"
    simulation: Simulation = Simulation()

    @field_validator("tasks")
    @classmethod
    def _builtin_tasks(cls, tasks: tuple[str, ...]) -> tuple[str, ...]:
        names = builtin_tasks()
        for name in tasks:  # never a path: the server reads no task file from elsewhere
            if name not in names:
                raise ValueError(f"unknown task '{name}': use one of {', '.join(names)}")
        return tasks

    @model_validator(mode="after")
    def _consistent(self) -> Design:
        names = [c.name for c in self.conditions]
        if len(set(names)) != len(names):
            raise ValueError(f"condition names must differ, got {', '.join(names)}")
        ids = [q.id for q in self.questionnaire]
        if len(set(ids)) != len(ids):
            raise ValueError(f"questionnaire ids must differ, got {', '.join(ids)}")
        if self.preference is not None and self.trials != 2:
            raise ValueError(
                f"the A/B preference needs exactly two trials, the design has {self.trials}: "
                "set `preference: null` or use two conditions with `repeats: 1`"
            )
        for text in self.instructions:
            try:
                text.format(title="", description="", plan="", trials=0)
            except (KeyError, IndexError, ValueError) as exc:
                raise ValueError(
                    f"instructions: {text[:40]!r}... uses an unknown placeholder {exc}: "
                    "use {title}, {description}, {plan} or {trials} (double {{ }} for braces)"
                ) from None
        return self

    @property
    def trials(self) -> int:
        """Trials per participant."""
        return len(self.conditions) * self.repeats

    def condition(self, name: str) -> Condition:
        for c in self.conditions:
            if c.name == name:
                return c
        raise MicobotError(f"the design has no condition '{name}'")

    def instructions_for(self, task: Task) -> list[str]:
        """The instructions with the task's title, description and plan filled in."""
        plan = "; ".join(f"({i}) {s.name}" for i, s in enumerate(task.plan, start=1))
        fill = {
            "title": task.title,
            "description": task.description,
            "plan": plan,
            "trials": self.trials,
        }
        return [text.format(**fill) for text in self.instructions]


@dataclass(frozen=True)
class LoadedDesign:
    """A design with the text it was read from (stored with the data) and its hash."""

    design: Design
    text: str
    path: str

    @property
    def sha256(self) -> str:
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()


def parse_design(text: str, path: str = "<string>") -> LoadedDesign:
    """Validate a design file's YAML text.

    Raises:
        DesignFileError: naming ``path``, each offending field and its line, and a fix.
    """
    root, data = read_yaml(text, path)  # TaskFileError for bad YAML: same shape
    if not isinstance(data, dict):
        raise DesignFileError(
            path,
            [Problem("", "a design must be a mapping", "start with `name: my_study`", 1)],
        )
    try:
        design = Design.model_validate(data)
    except ValidationError as exc:
        problems = [
            replace(p, fix=p.fix.replace("docs/tasks.md", "docs/study.md"))
            for p in schema_problems(exc, data, root)
        ]
        raise DesignFileError(path, problems) from None
    return LoadedDesign(design, text, path)


def load_design(path: Path | str) -> LoadedDesign:
    """Read and validate a design file.

    Raises:
        DesignFileError: when it cannot be read or is not a valid design.
    """
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise DesignFileError(
            name, [Problem("", f"cannot read it: {exc.strerror}", "check the path")]
        ) from None
    return parse_design(text, name)


@dataclass(frozen=True)
class Assignment:
    """What participant ``number`` does: their task and their conditions, in order."""

    number: int
    task: str
    conditions: tuple[str, ...]


def orders(design: Design) -> list[tuple[str, ...]]:
    """The rows of the counterbalancing scheme, before repeats.

    A Latin square's rows are Williams' balanced square (each condition follows each other
    equally often; for an odd number of conditions, the square and its mirror). Balanced
    random takes every permutation.
    """
    names = [c.name for c in design.conditions]
    n = len(names)
    if design.order is OrderScheme.BALANCED_RANDOM:
        return [tuple(p) for p in itertools.permutations(names)]
    first = [0]
    for k in range(1, n):  # 0, 1, n-1, 2, n-2, ...
        first.append((k + 1) // 2 if k % 2 else n - k // 2)
    rows = [tuple(names[(j + r) % n] for j in first) for r in range(n)]
    if n % 2:
        rows += [tuple(reversed(row)) for row in rows]
    return rows


def assign(design: Design, number: int) -> Assignment:
    """Participant ``number``'s task and order (0-based, in the order they were enrolled).

    Tasks rotate fastest, then the scheme's rows, so that every task meets every order
    equally often once ``len(tasks) x rows`` participants have enrolled. Balanced random
    shuffles the rows afresh for each such block (seeded by the design's ``seed``).
    """
    if number < 0:
        raise ValueError(f"participant numbers start at 0, got {number}")
    rows = orders(design)
    ntasks = len(design.tasks)
    task = design.tasks[number % ntasks]
    slot = number // ntasks
    block, within = divmod(slot, len(rows))
    if design.order is OrderScheme.BALANCED_RANDOM:
        rng = np.random.default_rng([design.seed, block])
        row = rows[int(rng.permutation(len(rows))[within])]
    else:
        row = rows[within]
    return Assignment(number, task, tuple(row) * design.repeats)


def trial_seed(design: Design, number: int, position: int) -> int:
    """The episode seed of a participant's trial (position 1-based): the robot's luck."""
    return (design.seed * 1_000_003 + number * 101 + position) % (2**31 - 1)
