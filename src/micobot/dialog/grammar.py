"""Grammar from the task's data: which things are plural, articles before things, and a check.

Lines are built from templates whose slots take the task's names ("The {thing} is still
where it was."), so whether a name is plural decides the verb. The task file may say so
(``plural:`` on an object, for mass nouns such as cutlery that inflect takes for plurals);
otherwise `inflect <https://pypi.org/project/inflect/>`_ reads the name's last word. Nothing
here is a rule for one template: :func:`agree` fixes a verb after any name of a thing, and
:func:`problems` is the check a sweep runs over every line the robot says.
"""

from __future__ import annotations

import re
from functools import cache

from micobot.skills import DEFAULT_SKILLS
from micobot.task import Furniture, Task, TaskObject

_SINGULAR_VERB = {
    "are": "is",
    "were": "was",
    "have": "has",
    "aren't": "isn't",
    "weren't": "wasn't",
    "haven't": "hasn't",
    "don't": "doesn't",
    "do": "does",
}
_PLURAL_VERB = {v: k for k, v in _SINGULAR_VERB.items()}
_VERB = "|".join(
    re.escape(v) for v in sorted({*_SINGULAR_VERB, *_PLURAL_VERB}, key=len, reverse=True)
)
_DETERMINERS = (
    "the|a|an|this|that|these|those|my|your|our|his|her|its|their|some|any|no|each|every|"
    "both|all|one|two|which|what|another"
)


@cache
def _engine() -> object:
    """inflect's engine, imported without typeguard's instrumentation.

    inflect 7 decorates its methods with typeguard's ``@typechecked``, which re-reads and
    re-compiles each of them when the module is imported: 1.4 s of every command's first
    line on this machine (jaraco/inflect#212, agronholm/typeguard#468). During that one
    import ``typechecked`` is the identity, so the methods are inflect's own, unchecked
    (they are only ever handed ``str`` here); whatever ``typeguard`` was in
    ``sys.modules`` before is put back.
    """
    import sys
    import types

    if "inflect" not in sys.modules:
        before = sys.modules.get("typeguard")
        stand_in = types.ModuleType("typeguard")
        stand_in.typechecked = _unchecked  # type: ignore[attr-defined]
        sys.modules["typeguard"] = stand_in
        try:
            import inflect
        finally:
            if before is None:
                del sys.modules["typeguard"]
            else:
                sys.modules["typeguard"] = before
    import inflect

    return inflect.engine()


def _unchecked(target: object = None, **_options: object) -> object:
    """``typeguard.typechecked`` as the identity, used bare or with options."""
    return target if target is not None else (lambda f: f)


def _inflect_plural(words: str) -> bool:
    head = words.split(" of ")[0]  # "bag of chips": the bag
    last = head.split()[-1] if head.split() else head
    return bool(_engine().singular_noun(last))  # type: ignore[attr-defined]


_PER_TASK: dict[int, tuple[Task, tuple[tuple[str, bool], ...], re.Pattern[str]]] = {}


def _per_task(task: Task) -> tuple[tuple[tuple[str, bool], ...], re.Pattern[str]]:
    """The task's names and the pattern over them, built once per task object."""
    cached = _PER_TASK.get(id(task))
    if cached is not None and cached[0] is task:
        return cached[1], cached[2]
    found = _names(task)
    alternatives = "|".join(re.escape(n) for n, _ in found)
    pattern = re.compile(
        rf"\b(?P<det>{_DETERMINERS})\s+(?P<name>{alternatives})\s+(?P<verb>{_VERB})\b",
        re.IGNORECASE,
    )
    if len(_PER_TASK) >= 64:
        _PER_TASK.pop(next(iter(_PER_TASK)))
    _PER_TASK[id(task)] = (task, found, pattern)
    return found, pattern


def names(task: Task) -> tuple[tuple[str, bool], ...]:
    """Every name a line may use for the task's things (names and aliases, lower case), with
    whether it is plural; longest first, so that "box lid" is matched before "box"."""
    return _per_task(task)[0]


def _name_pattern(task: Task) -> re.Pattern[str]:
    return _per_task(task)[1]


def _names(task: Task) -> tuple[tuple[str, bool], ...]:
    out: dict[str, bool] = {}
    things: list[TaskObject | Furniture] = [*task.objects, *task.furniture]
    for thing in things:
        own = thing.plural
        name = thing.name.replace("_", " ").lower()
        out[name] = own if own is not None else _inflect_plural(name)
        for alias in thing.aliases:
            alias = re.sub(r"^(?:the|a|an)\s+", "", alias.lower().strip())
            if alias and alias not in out:
                out[alias] = _inflect_plural(alias)
    return tuple(sorted(out.items(), key=lambda kv: len(kv[0]), reverse=True))


def plural(task: Task, name: str) -> bool:
    """Whether ``name`` (a thing's name or alias) is plural."""
    lowered = name.lower()
    for known, is_plural in names(task):
        if known == lowered:
            return is_plural
    return _inflect_plural(lowered)


def agree(text: str, task: Task) -> str:
    """``text`` with each verb after a thing's name agreeing with it ("the toy blocks is" ->
    "the toy blocks are")."""

    def fix(m: re.Match[str]) -> str:
        verb = m.group("verb")
        lower = verb.lower()
        table = _PLURAL_VERB if plural(task, m.group("name")) else _SINGULAR_VERB
        right = table.get(lower, lower)
        if right == lower:
            return m.group(0)
        right = right.capitalize() if verb[:1].isupper() else right
        return f"{m.group('det')} {m.group('name')} {right}"

    return _name_pattern(task).sub(fix, text)


def activity(task: Task) -> str:
    """The task's title as a verb phrase with articles ("Pour package into bowl" -> "pour
    the package into the bowl")."""
    text = task.title.lower()
    spans = _spans(task, text)
    for start, _end in sorted(spans, reverse=True):
        before = text[:start].split()
        if not before or not re.fullmatch(_DETERMINERS, before[-1]):
            text = f"{text[:start]}the {text[start:]}"
    return text


def _spans(task: Task, lowered: str) -> list[tuple[int, int]]:
    """Where things are named in ``lowered``, longest names first, without overlaps."""
    taken: list[tuple[int, int]] = []
    for name, _ in names(task):
        for m in re.finditer(rf"(?<![a-z])({re.escape(name)})(?![a-z])", lowered):
            if not any(m.start() < end and start < m.end() for start, end in taken):
                taken.append((m.start(), m.end()))
    return taken


@cache
def _base_verbs() -> frozenset[str]:
    return frozenset(skill.phrase.split()[0] for skill in DEFAULT_SKILLS.values())


def problems(text: str, task: Task) -> list[str]:
    """What is wrong with ``text`` as English about ``task``'s things: a verb that does not
    agree with the thing before it, a thing named with no article, or a bare verb after a
    preposition ("taking care of open the package"). Empty: none found."""
    found: list[str] = []
    for m in _name_pattern(task).finditer(text):
        verb = m.group("verb").lower()
        table = _PLURAL_VERB if plural(task, m.group("name")) else _SINGULAR_VERB
        if table.get(verb, verb) != verb:
            found.append(f"'{m.group(0)}': the verb does not agree with '{m.group('name')}'")
    lowered = text.lower()
    with_article: list[int] = []  # ends of names that had their article
    for start, end in sorted(_spans(task, lowered)):
        before = lowered[:start].split()
        prev = re.sub(r"[^a-z']", "", before[-1]) if before else ""
        shared = prev in ("and", "or") and any(
            lowered[e:start].strip() in ("and", "or") for e in with_article
        )  # "the window and seats": one article for both
        if re.fullmatch(_DETERMINERS, prev) or shared:
            with_article.append(end)
        else:
            found.append(f"'{lowered[start:end]}' has no article")
    verbs = "|".join(sorted(_base_verbs()))
    for m in re.finditer(rf"\b(?:of|about|after|before|without|for)\s+({verbs})\b", lowered):
        found.append(f"'{m.group(0)}': a bare verb after a preposition")
    return found
