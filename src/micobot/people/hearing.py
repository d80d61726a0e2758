"""How a simulated person reads the robot's words: its own listener, not the robot's parser.

A person v2 is never handed the robot's structured act. It hears a line of text and works
out, from the task's own vocabulary, what the robot asks of it and what the robot says it
will or cannot do. This module is a separate code path from the robot's language
understanding (:mod:`micobot.dialog.understanding`) and shares none of its rules: what the
robot says badly, the person hears badly.

The reading, clause by clause:

1. A clause's speaker role comes from its first pronoun: "I", "I'll", "me" are the robot;
   "you", "your" are the person. A clause with none continues the previous one ("Could
   you help me with this: open the package?"), as does its negation.
2. The steps a clause names: an abstract step by its name or alias ("open the package"),
   unless the clause also names an object that only one of that step's low-level steps
   uses ("open the package with the scissors" is the cutting alone); else low-level steps
   by their main object (by name, alias or plural) and, when the clause has one, a verb
   that fits the skill ("bring", "fetch" for ``pickplace``). Only steps not yet done are
   meant. Every object a clause names must belong to a step it names: "open the bowl
   with the scissors" names no step of this plan, and "bring the bowl to the couch" is
   not the step that brings it to the table.
3. A request clause without steps ("Could you do it?", "Would you?") refers to the steps
   named last.

A line that asks the person something it cannot pin to steps is *unclear*: the person
asks back.

What a line means depends on the task, the line and the first step not yet done alone, and
the robot says the same few lines again and again (87% of the readings in a bench sweep
are of a line read before): a process shares one :class:`Listener` per task
(:func:`listener`), which keeps its readings (issue 19).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from functools import cached_property

from micobot.task import Furniture, Task, TaskObject
from micobot.taskcache import BoundedCache, task_key

_VERBS: dict[str, tuple[str, ...]] = {
    "pickplace": ("bring", "take", "fetch", "carry", "move", "get", "grab", "place", "put"),
    "pick_open_place": ("open", "cut"),
    "pick_pour_place": ("pour", "empty", "tip"),
    "put_on": ("put", "attach", "mount", "screw", "fit", "install", "fix", "fasten"),
    "switch": ("put", "switch", "change", "swap", "mount", "fit"),
    "fold": ("fold",),
    "cover": ("cover", "put", "close"),
    "wrap": ("wrap", "tie"),
    "cut_put": ("cut", "trim", "tape", "stick"),
    "wipe": ("wipe", "clean"),
    "turn_on": ("turn", "switch", "start", "preheat"),
    "light": ("light",),
}
"""The person's own verbs for each skill (they know what fetching or fixing looks like)."""
_MAIN: dict[str, int] = {
    "pickplace": 0,
    "pick_open_place": 1,
    "pick_pour_place": 0,
    "put_on": 0,
    "switch": 0,
    "fold": 0,
    "cover": 1,
    "wrap": 0,
    "cut_put": 0,
    "wipe": 0,
    "turn_on": 0,
    "light": 0,
}
"""Which argument a step is about, for each skill (what the person listens for)."""

_CLAUSE_MARKS = r"[,;:!?.]+|\s+-\s+|\s+(?:but|so|then|and then)\s+"
_ROBOT = re.compile(r"\b(?:i|i'm|i'll|i'd|i've|me|my|myself|let me|let's)\b")
_PERSON = re.compile(r"(?<!for )(?<!thank )(?<!with )\b(?:you|you're|you'll|your|yourself)\b")
_I_WILL = re.compile(r"\b(?:i can|i'll|i will|let me|i'd be happy)\b")
_CANNOT = re.compile(
    r"\b(?:can't|cannot|can not|unable|not able|won't be able|beyond|isn't something|"
    r"couldn't|not capable)\b"
)
_THING_I_CANT = re.compile(r"\b(?:thing|something) i can't\b")
_ASKS = re.compile(
    r"\b(?:could you|would you|can you|will you|would you mind|do you mind|please|"
    r"help me|help with|if you could|would you be able|could you help)\b"
)


class Role(Enum):
    """Whose steps a clause names."""

    ROBOT = "robot"
    PERSON = "person"


@dataclass(frozen=True)
class Heard:
    """What the person understood of one robot line.

    Attributes:
        asked: The steps (0-based) the words ask the person to do.
        offered: The steps the robot says it will do.
        cannot: The steps the robot says it cannot do (a reason, for the person).
        asks: The words ask the person something.
        unclear: The words ask something the person cannot pin to steps of the plan.
    """

    asked: tuple[int, ...] = ()
    offered: tuple[int, ...] = ()
    cannot: tuple[int, ...] = ()
    asks: bool = False
    unclear: bool = False


@dataclass(frozen=True)
class _Mention:
    start: int
    end: int
    name: str  # an object's or furniture's name, or "#a" for abstract step a


class Listener:
    """A person's reading of the robot's words, for one task.

    Args:
        task: The task: its objects, furniture, abstract steps and their aliases.
        remember: How many readings it keeps (a reading is a pure function of the line and
            the next step; 0 keeps none).
    """

    def __init__(self, task: Task, *, remember: int = 4096) -> None:
        self.task = task
        self._readings: BoundedCache[Heard] | None = BoundedCache(remember) if remember else None

    @cached_property
    def _things(self) -> list[tuple[re.Pattern[str], str]]:
        """Patterns for every object and piece of furniture, longest words first."""
        names: list[tuple[str, str]] = []
        entities: list[TaskObject | Furniture] = [*self.task.objects, *self.task.furniture]
        for entity in entities:
            for words in {entity.name.replace("_", " "), *entity.aliases}:
                words = re.sub(r"^(?:the|a|an)\s+", "", words.lower()).strip()
                if words:
                    names.append((words, entity.name))
        names.sort(key=lambda pair: -len(pair[0]))
        return [
            (re.compile(r"\b" + re.escape(words) + r"(?:s|es)?\b"), name) for words, name in names
        ]

    @cached_property
    def _abstracts(self) -> list[tuple[re.Pattern[str], int]]:
        phrases: list[tuple[str, int]] = []
        for a, abstract in enumerate(self.task.plan):
            for words in {abstract.name.lower(), *(x.lower() for x in abstract.aliases)}:
                if words.strip():
                    phrases.append((words.strip(), a))
        phrases.sort(key=lambda pair: -len(pair[0]))
        return [(re.compile(r"\b" + re.escape(words) + r"\b"), a) for words, a in phrases]

    def read(self, text: str, next_step: int) -> Heard:
        """What ``text`` asks of the person and says of the robot, when ``next_step`` is the
        first step not yet done."""
        if self._readings is None:
            return self._read(text, next_step)
        return self._readings.get((text, next_step), lambda: self._read(text, next_step))

    def _read(self, text: str, next_step: int) -> Heard:
        clean = text.lower().replace("\u2019", "'")
        asked: list[int] = []
        offered: list[int] = []
        cannot: list[int] = []
        asks = unclear = False
        role: Role | None = None
        last: list[int] = []  # the steps named last, for "Could you do it?"
        run_of: tuple[Role | None, bool] | None = None
        for sentence in _SENTENCE.split(clean):
            negated = False  # a "can't" holds to the end of its sentence, for its speaker
            for clause in (c.strip() for c in _CLAUSE.split(sentence)):
                if not clause:
                    continue
                own = _role(clause)
                if _CANNOT.search(clause):
                    negated = True
                elif (own is not None and own is not role) or _I_WILL.search(clause):
                    negated = False  # "..., but I can bring the bowl": a new claim
                if own is not None:
                    role = own
                steps, confused = self._steps(clause, next_step, last)
                if confused:  # it asks me for something this plan does not have
                    if role is not Role.ROBOT:
                        unclear = asks = True
                    continue
                if not steps:
                    if role is Role.ROBOT and negated and last and _PRONOUN.search(clause):
                        # "Could you open it? I can't do it myself": a reason for those
                        cannot += [s for s in last if s not in cannot]
                    if role is Role.PERSON and _ASKS.search(clause):
                        asks = True  # "Could you do it?", "Would you?": the steps named last
                        if last:
                            asked += [s for s in last if s not in asked]
                        else:
                            unclear = True
                    continue
                # "I can't bring the ribbons and wrap them. Could you take it?": both
                same_run = (role, negated) == run_of
                last = [*last, *(s for s in steps if s not in last)] if same_run else steps
                run_of = (role, negated)
                if role is Role.ROBOT and (negated or _THING_I_CANT.search(clause)):
                    cannot += [s for s in steps if s not in cannot]
                elif role is Role.ROBOT:
                    offered += [s for s in steps if s not in offered]
                else:  # the person's, or a bare order ("please open the package")
                    asks = True
                    asked += [s for s in steps if s not in asked]
        asked = [s for s in asked if s not in offered]
        return Heard(
            tuple(sorted(asked)),
            tuple(sorted(offered)),
            tuple(sorted(cannot)),
            asks or bool(asked),
            unclear and not asked,
        )

    def _steps(
        self, clause: str, next_step: int, before: Sequence[int] = ()
    ) -> tuple[list[int], bool]:
        """The steps ``clause`` names, and whether it names a thing no named step uses
        (``before``: the steps named last, which a clause may go on about: "cut some tape
        with the shears and put it on the box")."""
        task = self.task
        remaining = range(next_step, len(task.steps))
        mentions = self._mentions(clause)
        things = [m for m in mentions if not m.name.startswith("#")]
        steps: list[int] = []
        for m in mentions:
            if not m.name.startswith("#"):
                continue
            bundle = [s for s in task.bundles[int(m.name[1:])] if s in remaining]
            named = {t.name for t in things}
            inside = {t.name for t in things if m.start <= t.start and t.end <= m.end}
            # "open the package with the scissors": the one low-level step using them all
            narrowed = [s for s in bundle if named <= set(task.steps[s].primitive.args)]
            steps += narrowed if named - inside and narrowed else bundle
        abstract = [m for m in mentions if m.name.startswith("#")]
        loose = [t for t in things if not any(m.start <= t.start < m.end for m in abstract)]
        verbs = set(re.findall(r"[a-z']+", clause))
        named = {t.name for t in loose}
        if before and not steps and _PRONOUN.search(clause):
            used = {arg for s in before for arg in task.steps[s].primitive.args}
            if named <= used:  # "... and put it on the basket": still the step before
                return [], False
        for t in loose:
            candidates = []
            for s in remaining:
                primitive = task.steps[s].primitive
                main = _MAIN.get(primitive.skill, 0)
                if main >= len(primitive.args) or primitive.args[main] != t.name or s in steps:
                    continue
                if verbs & set(_VERBS.get(primitive.skill, ())) or not verbs & _ALL_VERBS:
                    candidates.append(s)
            if candidates:  # the step whose other things were named too; else the nearest
                steps.append(
                    max(
                        candidates,
                        key=lambda s: (len(named & set(task.steps[s].primitive.args)), -s),
                    )
                )
        if not steps and before:  # going on about the steps named last
            used = {arg for s in before for arg in task.steps[s].primitive.args}
            return [], any(t.name not in used for t in loose)
        used = {arg for s in steps for arg in task.steps[s].primitive.args}
        confused = any(t.name not in used for t in loose) or (bool(loose) and not steps)
        return sorted(set(steps)), confused

    def _mentions(self, clause: str) -> list[_Mention]:
        found: list[_Mention] = []

        def free(start: int, end: int) -> bool:
            return all(end <= m.start or start >= m.end for m in found)

        for pattern, a in self._abstracts:
            for match in pattern.finditer(clause):
                if free(match.start(), match.end()):
                    found.append(_Mention(match.start(), match.end(), f"#{a}"))
        things: list[_Mention] = []
        for pattern, name in self._things:  # longest first: "coffee table" before "table"
            for match in pattern.finditer(clause):
                if all(match.end() <= m.start or match.start() >= m.end for m in things):
                    things.append(_Mention(match.start(), match.end(), name))
        return sorted([*found, *things], key=lambda m: m.start)


_ALL_VERBS = frozenset(v for verbs in _VERBS.values() for v in verbs)
_PRONOUN = re.compile(r"\b(?:it|them|that|this)\b")
_SENTENCE = re.compile(r"[.!?]+(?:\s+|$)")
# "bring the ribbons to the table and wrap them around the box": two clauses, two verbs
_CLAUSE = re.compile(_CLAUSE_MARKS + r"|\s+and\s+(?=(?:" + "|".join(sorted(_ALL_VERBS)) + r")\b)")


_LISTENERS: BoundedCache[Listener] = BoundedCache(64)


def listener(task: Task) -> Listener:
    """This process's listener for ``task``, shared by every person of every episode of it
    (keyed by the task's content: an edited task gets a listener of its own)."""
    return _LISTENERS.get(task_key(task), lambda: Listener(task))


def _role(clause: str) -> Role | None:
    """The speaker role of a clause: from its first pronoun, if any."""
    robot, person = _ROBOT.search(clause), _PERSON.search(clause)
    if robot and person:
        return Role.ROBOT if robot.start() < person.start() else Role.PERSON
    if robot:
        return Role.ROBOT
    if person:
        return Role.PERSON
    return None
