"""Wording for templates: steps and objects in words, with the names people use.

Templates are versioned package data (``dialog/templates/*.yaml``). Steps are described
with their abstract step's name when they cover a whole abstract step ("open the
package"), and otherwise with their skill's phrase; objects are named by their name or,
at random, one of their aliases, so that a listener's understanding is really exercised.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from functools import cache
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from micobot.agent import Agent
from micobot.dialog.grammar import agree
from micobot.skills import DEFAULT_SKILLS
from micobot.task import Furniture, Task, TaskObject
from micobot.taskcache import BoundedCache, task_key
from micobot.yamldata import package_yaml

if TYPE_CHECKING:
    from micobot.interaction import Move


@cache
def templates(name: str) -> Mapping[str, Any]:
    """The template file ``dialog/templates/<name>.yaml`` (``human`` or ``robot``)."""
    data = package_yaml("micobot.dialog", "templates", f"{name}.yaml")
    assert isinstance(data, dict), name
    return data


def choose(options: Sequence[str], rng: np.random.Generator) -> str:
    return options[int(rng.integers(len(options)))]


def spoken(task: Task, entity: str, rng: np.random.Generator | None = None) -> str:
    """``entity`` in words: its name, or with ``rng`` sometimes one of its aliases."""
    words = entity.replace("_", " ")
    if rng is None:
        return words
    spec = task.object_named(entity) or task.furniture_named(entity)
    aliases = [a for a in (spec.aliases if spec else ()) if a]
    if aliases and rng.random() < 0.5:
        # Templates say "the {obj}": an alias's own article would double it.
        return re.sub(r"^(?:the|a|an)\s+", "", choose(aliases, rng))
    return words


def describe_steps(
    task: Task,
    steps: Sequence[int],
    rng: np.random.Generator | None = None,
    *,
    naming: Naming | None = None,
) -> str:
    """The steps in words, preferring whole abstract steps' names. With ``naming``, every
    thing has its one name of the episode (and each abstract step its first name)."""
    if not steps:
        return "that"
    wanted = sorted(set(steps))
    parts: list[str] = []
    i = 0
    while i < len(wanted):
        step = task.steps[wanted[i]]
        bundle = task.bundles[step.abstract]
        covered = [s for s in wanted[i:] if s in bundle]
        abstract = task.plan[step.abstract]
        if len(covered) == len(bundle) and len(bundle) > 1:
            names = [a for a in abstract.aliases if a] or [abstract.name.lower()]
            named = naming is None and rng is not None
            parts.append(choose(names, rng) if named and rng is not None else names[0])
            i += len(covered)
        else:
            parts.append(describe_primitive(task, wanted[i], rng, naming=naming))
            i += 1
    if len(parts) == 1:
        return parts[0]
    return ", ".join(parts[:-1]) + " and " + parts[-1]


def describe_primitive(
    task: Task,
    index: int,
    rng: np.random.Generator | None = None,
    *,
    naming: Naming | None = None,
) -> str:
    """One low-level step in words (``bring the shears to the coffee table``)."""
    primitive = task.steps[index].primitive
    skill = DEFAULT_SKILLS.get(primitive.skill)
    if skill is None:
        return str(primitive)
    args = skill.bind(primitive.args)
    if naming is not None:
        return skill.phrase.format(**{k: naming.name(v) for k, v in args.items()})
    return skill.phrase.format(**{k: spoken(task, v, rng) for k, v in args.items()})


class _Names:
    """What :class:`Naming` reads from a task: the patterns of its things' names and of its
    abstract steps, and what each text it was asked about mentions. Made once per task
    content in a process (issue 19: every episode compiled them again, and a robot that
    words a line re-reads the last eight lines of the dialog); immutable but for the
    memo, whose values are tuples."""

    def __init__(self, task: Task) -> None:
        names: list[tuple[str, str, bool]] = []  # (words, entity, an alias?)
        entities: list[TaskObject | Furniture] = [*task.objects, *task.furniture]
        for entity in entities:
            names.append((entity.name.replace("_", " "), entity.name, False))
            for alias in entity.aliases:
                words = re.sub(r"^(?:the|a|an)\s+", "", alias.lower()).strip()
                if words:
                    names.append((words, entity.name, True))
        names.sort(key=lambda n: -len(n[0]))  # "coffee table" before "table"
        # An abstract step's name ("change the drill bit") is the step's, not the thing's.
        phrases = {p.lower() for a in task.plan for p in (a.name, *a.aliases) if p}
        self.steps = tuple(
            re.compile(r"\b" + re.escape(p) + r"\b") for p in sorted(phrases, key=len, reverse=True)
        )
        self.names = tuple(
            (re.compile(r"\b" + re.escape(words) + r"\b"), words, name, alias)
            for words, name, alias in names
        )
        self._said: BoundedCache[tuple[tuple[str, str], ...]] = BoundedCache(4096)

    def mentions(self, text: str) -> tuple[tuple[str, str], ...]:
        return self._said.get(text, lambda: self._read(text))

    def _read(self, text: str) -> tuple[tuple[str, str], ...]:
        said, found = text.lower(), []
        things = [m.span() for pattern, *_ in self.names for m in pattern.finditer(said)]
        for step in self.steps:
            # an abstract step's name goes, unless a thing's name runs on past its end
            # ("fold the box" in "fold the box flap" is the flap's)
            for m in reversed(list(step.finditer(said))):
                if not any(t0 < m.end() < t1 for t0, t1 in things):
                    said = said[: m.start()] + " " + said[m.end() :]
        for pattern, words, name, _alias in self.names:
            if pattern.search(said):
                found.append((name, words))
                said = pattern.sub(" ", said)  # "coffee table" is not also "table"
        return tuple(found)


_NAMES: BoundedCache[_Names] = BoundedCache(32)


class Naming:
    """One name per thing per episode: the name the person last used for it, else the task
    file's own. Aliases are for understanding people, not for variety in the robot's words
    (a listener who hears "the drill" and then "the screwdriver" may think of two things).

    Args:
        task: The task whose objects and furniture are named.
    """

    def __init__(self, task: Task) -> None:
        self.task = task
        self._used: dict[str, str] = {}
        self._names = _NAMES.get(task_key(task), lambda: _Names(task))

    def reset(self) -> None:
        """Start an episode: every thing goes back to the task file's name."""
        self._used = {}

    def mentions(self, text: str) -> list[tuple[str, str]]:
        """Every (thing, the words that named it) in ``text``, longest names first."""
        return list(self._names.mentions(text))

    def hear(self, text: str) -> None:
        """Take up the names the person used in ``text``."""
        for name, words in self.mentions(text):
            self._used[name] = words

    def name(self, entity: str) -> str:
        return self._used.get(entity, entity.replace("_", " "))


def main_object(task: Task, steps: Sequence[int], rng: np.random.Generator | None = None) -> str:
    """The first object the steps handle, in words."""
    if not steps:
        return "it"
    return spoken(task, task.steps[min(steps)].primitive.args[0], rng)


def _turns(
    robot_steps: Sequence[int], human_steps: Sequence[int]
) -> list[tuple[Agent, tuple[int, ...]]]:
    """The split's steps in plan order, as runs of one doer's consecutive steps."""
    doers = {**dict.fromkeys(robot_steps, Agent.ROBOT), **dict.fromkeys(human_steps, Agent.HUMAN)}
    runs: list[tuple[Agent, tuple[int, ...]]] = []
    for step in sorted(doers):
        if runs and runs[-1][0] is doers[step]:
            runs[-1] = (doers[step], (*runs[-1][1], step))
        else:
            runs.append((doers[step], (step,)))
    return runs


def fill(template: str, **slots: str) -> str:
    """Fill ``template``'s slots; the first letter is capitalised."""
    text = template.format(**slots)
    return text[:1].upper() + text[1:]


class Generation(Protocol):
    """The robot's words for a verbal move (templates, or a language model)."""

    def reset(self) -> None:
        """Start an episode (the names used so far are forgotten)."""
        ...

    def line(
        self,
        move: Move,
        robot_steps: Sequence[int],
        human_steps: Sequence[int],
        rng: np.random.Generator,
        *,
        dialog: Sequence[tuple[str, str]] = (),
    ) -> str:
        """One line saying ``move`` about the given 0-based steps; ``dialog`` is the latest
        ``(speaker, text)`` lines."""
        ...


class TemplateGeneration:
    """The offline engine's words: a template from ``robot.yaml`` (the move's key in
    :data:`~micobot.interaction.MOVES`), its slots filled with the steps in words."""

    def __init__(self, task: Task) -> None:
        self.task = task
        self.naming = Naming(task)

    def reset(self) -> None:
        self.naming.reset()

    def line(
        self,
        move: Move,
        robot_steps: Sequence[int],
        human_steps: Sequence[int],
        rng: np.random.Generator,
        *,
        dialog: Sequence[tuple[str, str]] = (),
    ) -> str:
        task, spec, naming = self.task, move.spec, self.naming
        for speaker, text in dialog:
            if speaker == "human":
                naming.hear(text)
        key = spec.template_for(robot_steps)
        if spec.about is None:
            slots = {
                "robot_part": describe_steps(task, robot_steps, rng, naming=naming),
                "human_part": describe_steps(task, human_steps, rng, naming=naming),
            }
            # every split is said in the plan's order: the robot's part first, the
            # person's part first, or in turns when the parts interleave
            turns = _turns(robot_steps, human_steps)
            if len(turns) > 2:
                key = f"{key}_in_turn"
                slots["turns"] = ", then ".join(
                    f"{'I' if doer is Agent.ROBOT else 'you'} "
                    f"{describe_steps(task, run, rng, naming=naming)}"
                    for doer, run in turns
                )
            elif turns and turns[0][0] is Agent.HUMAN:
                key = f"{key}_you_first"
        else:
            steps = robot_steps if spec.about is Agent.ROBOT else human_steps
            slots = {"steps": describe_steps(task, steps, rng, naming=naming)}
        reasons = [task.steps[s].robot.why for s in human_steps]
        if spec.template_with_reason is not None and reasons and all(reasons):
            key = spec.template_with_reason
            slots["reason"] = "; ".join(dict.fromkeys(r for r in reasons if r))
        line = fill(choose(templates("robot")[key], rng), **slots)
        if spec.about is None:  # a split says why the robot leaves the person's part to them
            line = f"{self._split_reason(human_steps, rng)}{line}"
        return agree(line, task)

    def _split_reason(self, human_steps: Sequence[int], rng: np.random.Generator) -> str:
        """ "I can't wrap the ribbons myself: {why}. ", for the person's steps of a split
        that the task gives a reason for (nothing when it gives none)."""
        why = [s for s in human_steps if self.task.steps[s].robot.why]
        if not why:
            return ""
        reasons = "; ".join(dict.fromkeys(str(self.task.steps[s].robot.why) for s in why))
        steps = describe_steps(self.task, why, rng, naming=self.naming)
        said = fill(choose(templates("robot")["split_reason"], rng), steps=steps, reason=reasons)
        return f"{said[0].upper()}{said[1:]} "
