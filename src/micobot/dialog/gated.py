"""Regexes that are not run on a text that cannot match them.

Python's ``re`` tries a pattern at every position of a text unless the pattern begins with
a literal, and the parser's cue patterns begin with ``\\b`` and a long alternation: on a
line of two hundred characters one such search costs 10 to 20 µs, and a line is read with
about a hundred of them. Most of those searches find nothing. A :class:`Gated` pattern
knows pieces of text of which every match holds one (its *needles*, worked out from the
pattern's own syntax tree) and asks the regex only when the text holds one: a substring
test costs tens of nanoseconds. The answers are the regex's own, always.

A pattern whose every match begins at a word's edge also knows the first two characters
there (its *starts*). ``search`` on a longer text then asks ``match`` only at the
text's word edges that begin so, instead of letting ``re`` try the pattern at every place:
``re`` skips ahead only to a literal prefix, and ``\\b`` is none. The first match found in
order of place is ``search``'s own.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from functools import cached_property, lru_cache
from re import _constants as sre  # type: ignore[attr-defined]
from re import _parser  # type: ignore[attr-defined]
from typing import Any

_Needles = frozenset[str]


def _tree(pattern: re.Pattern[str]) -> Any:
    return _parser.parse(pattern.pattern, pattern.flags)


def needles(pattern: re.Pattern[str], tree: Any = None) -> tuple[str, ...] | None:
    """Strings of which the text holds at least one whenever ``pattern`` matches it
    somewhere (lookarounds included: what they look at is in the text too); ``None`` when
    the pattern gives none (it may match an empty string, or ignores case)."""
    if pattern.flags & re.IGNORECASE:
        return None
    found = _required(_tree(pattern) if tree is None else tree)
    if not found or len(found) > MAX_NEEDLES:
        return None
    return tuple(sorted(found, key=lambda s: (len(s), s)))  # the likeliest first


MAX_NEEDLES = 48
"""More needles than this cost about what the regex costs: the pattern is not gated."""


def _required(items: Any) -> _Needles | None:
    """Of a sequence of regex items, the most selective set of strings one of which every
    match holds; ``None`` if there is none."""
    options: list[_Needles] = []
    run: list[str] = []

    def close_run() -> None:
        if run:
            options.append(frozenset(["".join(run)]))
            run.clear()

    for op, av in items:
        if op is sre.LITERAL:
            run.append(chr(av))
            continue
        close_run()
        inner: _Needles | None = None
        if op is sre.SUBPATTERN and not av[1] & re.IGNORECASE:  # not "(?i:...)"
            inner = _required(av[-1])
        elif op is sre.BRANCH:
            alternatives = [_required(alt) for alt in av[1]]
            if all(a is not None for a in alternatives):
                inner = frozenset().union(*alternatives)  # type: ignore[arg-type]
        elif op in (sre.MAX_REPEAT, sre.MIN_REPEAT, sre.POSSESSIVE_REPEAT) and av[0] >= 1:
            inner = _required(av[2])
        elif op is sre.ASSERT:  # (?=...) and (?<=...): what they see is in the text
            inner = _required(av[1])
        elif op is sre.ATOMIC_GROUP:
            inner = _required(av)
        elif op is sre.IN and all(kind is sre.LITERAL for kind, _ in av):
            inner = frozenset(chr(c) for _, c in av)  # [abc]: one of its characters
        if inner:
            options.append(inner)
    close_run()
    if not options:
        return None
    # the set whose shortest string is longest finds the fewest false alarms
    return max(options, key=lambda o: (min(len(s) for s in o), -len(o)))


def starts(pattern: re.Pattern[str], tree: Any = None) -> frozenset[str] | None:
    """The first two characters of every match of ``pattern``, which begins at a word's
    edge (behind ``\\b`` or ``^``); ``None`` when some match may begin elsewhere, or with a
    class of characters, or holds fewer than two."""
    if pattern.flags & (re.IGNORECASE | re.ASCII | re.LOCALE | re.MULTILINE):
        return None  # case-blind, another \\b, or a "^" after every line break
    found = _beginnings(list(_tree(pattern) if tree is None else tree), "", False)
    if found is None:
        return None
    if min(len(s) for s in found) < START_LENGTH:
        return None  # a one-letter word's match: the look-up is for two characters
    return frozenset(found)


_UNKNOWN = (None, None)
"""An item whose text cannot be told: a beginning stops before it."""
_WORD_EDGES = (sre.AT_BOUNDARY, sre.AT_BEGINNING, sre.AT_BEGINNING_STRING, sre.AT_BEGINNING_LINE)
START_LENGTH = 2


def _beginnings(items: list[Any], done: str, at_edge: bool) -> set[str] | None:
    """The beginnings of what ``items`` match, after ``done`` was matched (``at_edge``: a
    word's edge is asserted where ``done`` began); ``None`` if one cannot be told."""
    if len(done) >= START_LENGTH:
        return {done}
    if not items:
        return {done} if done else None
    (op, av), rest = items[0], items[1:]
    if op is sre.LITERAL:
        if not done and not at_edge:
            return None
        return _beginnings(rest, done + chr(av), at_edge)
    if op is sre.AT:
        return _beginnings(rest, done, at_edge or (not done and av in _WORD_EDGES))
    if op in (sre.ASSERT, sre.ASSERT_NOT):  # looks, takes nothing: what follows begins
        return _beginnings(rest, done, at_edge)
    alternatives: list[list[Any]]
    if op is sre.SUBPATTERN and not av[1] and not av[2]:  # no flags set or cleared inside
        alternatives = [list(av[-1]) + rest]
    elif op is sre.ATOMIC_GROUP:
        alternatives = [list(av) + rest]
    elif op is sre.BRANCH:
        alternatives = [list(alt) + rest for alt in av[1]]
    elif op is sre.IN and all(kind is sre.LITERAL for kind, _ in av):
        alternatives = [[(sre.LITERAL, c), *rest] for _, c in av]
    elif op in (sre.MAX_REPEAT, sre.MIN_REPEAT, sre.POSSESSIVE_REPEAT):
        once = [*av[2], _UNKNOWN]  # what follows one repetition is not told
        alternatives = [once] if av[0] >= 1 else [once, rest]
    else:
        return {done} if done else None  # a class, any character, a group's reference...
    found: set[str] = set()
    for alternative in alternatives:
        more = _beginnings(alternative, done, at_edge)
        if more is None:
            return None
        found |= more
    return found


@lru_cache(maxsize=1024)
def _edges(text: str) -> dict[str, list[int]]:
    """The places of ``text`` where a match that begins at a word's edge may begin (its
    start, and every word's start and end), by the characters there."""
    heads: dict[str, list[int]] = {text[:START_LENGTH]: [0]}
    for m in _WORD.finditer(text):
        for place in m.span():
            head = text[place : place + START_LENGTH]
            if place and head:
                heads.setdefault(head, []).append(place)
    return heads


_WORD = re.compile(r"\w+")
INDEXED_LENGTH = 24
"""A text shorter than this is searched by the regex alone: a look-up costs what it saves."""


class Gated:
    """A compiled pattern, asked only of texts that hold one of its needles.

    ``search``, ``match``, ``fullmatch``, ``finditer``, ``findall``, ``sub``, ``subn`` and
    ``split`` give what the pattern gives; anything else is the pattern's own.
    """

    __slots__ = ("_known", "_needles", "_starts", "regex")

    def __init__(self, regex: re.Pattern[str]) -> None:
        self.regex = regex
        # worked out at the first question, not at import: a module holds hundreds of
        # patterns, and a process that imports it may never ask most of them anything
        self._needles: tuple[str, ...] | None = None
        self._starts: frozenset[str] | None = None
        self._known = False

    @property
    def needles(self) -> tuple[str, ...] | None:
        """The pieces of text one of which every match holds (``None``: not gated)."""
        if not self._known:
            tree = _tree(self.regex)  # parsed once for both
            self._needles, self._starts = needles(self.regex, tree), starts(self.regex, tree)
            self._known = True
        return self._needles

    @property
    def pattern(self) -> str:
        """The source of the regex (as ``re.Pattern.pattern``)."""
        return self.regex.pattern

    def _may(self, text: str) -> bool:
        found = self._needles if self._known else self.needles
        if found is None:
            return True
        for needle in found:  # noqa: SIM110 (a loop: any() of a generator costs more)
            if needle in text:
                return True
        return False

    def search(self, text: str, *args: Any) -> re.Match[str] | None:
        if not self._may(text):
            return None
        begins = self._starts
        if begins is None or args or len(text) < INDEXED_LENGTH:
            return self.regex.search(text, *args)
        heads = _edges(text)
        places = [place for head in begins.intersection(heads) for place in heads[head]]
        if places:
            match = self.regex.match
            for place in sorted(places):
                found = match(text, place)
                if found is not None:
                    return found
        return None

    def match(self, text: str, *args: Any) -> re.Match[str] | None:
        return self.regex.match(text, *args) if self._may(text) else None

    def fullmatch(self, text: str, *args: Any) -> re.Match[str] | None:
        return self.regex.fullmatch(text, *args) if self._may(text) else None

    def finditer(self, text: str, *args: Any) -> Iterator[re.Match[str]]:
        return self.regex.finditer(text, *args) if self._may(text) else iter(())

    def findall(self, text: str, *args: Any) -> list[Any]:
        return self.regex.findall(text, *args) if self._may(text) else []

    def sub(self, repl: Any, text: str, count: int = 0) -> str:
        return self.regex.sub(repl, text, count) if self._may(text) else text

    def subn(self, repl: Any, text: str, count: int = 0) -> tuple[str, int]:
        return self.regex.subn(repl, text, count) if self._may(text) else (text, 0)

    def split(self, text: str, maxsplit: int = 0) -> list[str | Any]:
        return self.regex.split(text, maxsplit) if self._may(text) else [text]

    def __reduce__(self) -> tuple[type[Gated], tuple[re.Pattern[str]]]:
        return Gated, (self.regex,)  # a copy works its needles out again: they are a memo

    def __getattr__(self, name: str) -> Any:
        if name in Gated.__slots__:  # not set yet (a copy being made)
            raise AttributeError(name)
        return getattr(self.regex, name)

    def __repr__(self) -> str:
        return f"Gated({self.regex!r}, needles={self.needles!r})"


def gated(source: str, flags: int = 0) -> Gated:
    """``re.compile(source, flags)``, gated."""
    return Gated(re.compile(source, flags))


class Substitutions:
    """Substitutions made one after another, as ``for p, r in pairs: text = p.sub(r, text)``.

    Which of them may apply is worked out once from the needles the text holds (one
    substring test a needle, not one call a substitution), and again only after one of
    them changes the text: a line of the parser's meets about 150 of them and changes by
    two or three.
    """

    def __init__(self, pairs: Sequence[tuple[str, str]]) -> None:
        self.steps = tuple((gated(p), r) for p, r in pairs)

    @cached_property
    def _index(self) -> tuple[frozenset[int], tuple[tuple[str, tuple[int, ...]], ...]]:
        """The substitutions always tried, and those each needle lets through (worked out
        at the first text, not at import)."""
        always = frozenset(i for i, (p, _) in enumerate(self.steps) if p.needles is None)
        by_needle: dict[str, list[int]] = {}
        for i, (p, _) in enumerate(self.steps):
            for needle in p.needles or ():
                by_needle.setdefault(needle, []).append(i)
        return always, tuple((n, tuple(i)) for n, i in by_needle.items())

    def _maybe(self, text: str, start: int) -> list[int]:
        """The substitutions from ``start`` on that may change ``text``, in order."""
        always, by_needle = self._index
        found = set(always)
        for needle, steps in by_needle:
            if needle in text:
                found.update(steps)
        return sorted(i for i in found if i >= start)

    def __call__(self, text: str) -> str:
        todo, k = self._maybe(text, 0), 0
        while k < len(todo):
            pattern, repl = self.steps[todo[k]]
            changed = pattern.regex.sub(repl, text)
            if changed != text:
                text, todo, k = changed, self._maybe(changed, todo[k] + 1), 0
            else:
                k += 1
        return text
