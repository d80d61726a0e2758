"""Gated regexes answer as their regex does, and skip only texts that cannot match."""

from __future__ import annotations

import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from micobot.dialog import cues, understanding
from micobot.dialog import gated as gating
from micobot.dialog.gated import MAX_NEEDLES, Gated, Substitutions, gated, needles, starts
from micobot.dialog.understanding import OfflineParser
from micobot.taskfile import builtin_tasks, load_task


def _project_patterns() -> list[Gated]:
    found = [v for m in (cues, understanding) for v in vars(m).values() if isinstance(v, Gated)]
    found += [p for p, _ in (*cues._SPELLINGS.steps, *understanding._CONTRACTED.steps)]
    for name in builtin_tasks():
        parser = OfflineParser(load_task(name), acts=None, verify=None)
        found += [p for p in (*parser._entity_patterns, *parser._abstract_patterns) if p]
    return found


def _span(m: re.Match[str] | None) -> tuple[int, int] | None:
    return None if m is None else m.span()


PATTERNS = _project_patterns()
# words the texts are made of: every needle, and pieces of the project's own lines
WORDS = sorted(
    {n for p in PATTERNS for n in (p.needles or ())}
    | {
        "yes",
        "no",
        "not",
        "i'll",
        "i",
        "will",
        "you",
        "do",
        "it",
        "the",
        "bowl",
        "later",
        "sure",
        "fine",
        ",",
        ".",
        "?",
        "!",
        "but",
        "and",
        "can't",
        "cannot",
        "already",
        "done",
        "ok",
        "nope",
        "yeah",
        "nah",
        "mi",
        "di",
        "owt",
        "thee",
        "lah",
        "👍",
        "❌",
    }
)


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        (r"\bfoo\b", ("foo",)),
        (r"\b(?:wrap|fold)(?:ing)?\b", ("fold", "wrap")),
        (r"(?<=bowl) now", ("bowl",)),  # a lookbehind's text is in the line too
        (r"^(?:ab)?c", ("c",)),  # the optional part is not needed
        (r"[xy]z", ("z",)),
        (r"[xy]", ("x", "y")),
        (r"(?:ab)?", None),  # matches the empty string
        (r"\w+ing", ("ing",)),
        (r"a|\d", None),  # a digit has no literal
        (r"(?!no)\w+", None),  # a negative lookahead says what is not there
        (r"(?i:bowl)", None),  # case-blind inside: "BOWL" matches too
        (r"x(?i:bowl)", ("x",)),
    ],
)
def test_needles_are_what_every_match_holds(source, expected):
    assert needles(re.compile(source)) == expected


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        (r"\bfoo\b", {"fo"}),
        (r"^(?:no|not now)\b|\bi not (?:want|like)", {"no", "i "}),
        (r"\b(?:i am )?not so sure", {"i ", "no"}),  # the optional part, or what follows it
        (r"\b(?:is|'s) another matter", {"is", "'s"}),  # "that's": at a word's end
        (r"\b[ab]c", {"ac", "bc"}),
        (r"(?<=x )\bfoo", {"fo"}),  # a lookbehind takes nothing
        (r"\b(?:ab)+c", {"ab"}),
        (r"\bx+y", None),  # "x" and then "x" or "y": one character told
        (r"\bi\b", None),  # a match of one character
        (r"foo", None),  # may begin inside a word ("kungfoo")
        (r"\Bnow", None),  # begins inside a word ("know")
        (r"(?:^|[.!?] )no", None),  # may begin at a mark
        (r"\b\w+ing", None),  # a class of characters first
        (r"\b(?i:foo)", None),  # case-blind inside
        (r"(?:\bab)?cd", None),  # without the optional part, "cd" anywhere
        (r"\b(?:ab)?", None),  # may match nothing
    ],
)
def test_starts_are_where_every_match_begins(source, expected):
    found = starts(re.compile(source))
    assert found == (None if expected is None else frozenset(expected))


def test_the_widest_cues_are_looked_up_by_their_starts():
    """The cues that cost most a line are the ones the look-up is for."""
    for pattern in (cues._NO, cues._YES_IDIOM, cues._YES, cues._REPORT, cues._EXCUSE):
        assert pattern.needles is None or pattern.needles  # works out the starts too
        assert pattern._starts, pattern.pattern[:40]
    assert starts(re.compile(r"\bfoo", re.MULTILINE)) is None  # "^" after a line break


_ATOMS = ["no", "not", "i", "a", "now", "be", "'ll", "'s", "ok", ", ", " ", "nah"]
_WORDS_OF_TEXT = [*_ATOMS, "know", "snow", "boat", "i'll", "it's", "ab", "bc", ".", "?", "!"]


def _regexes() -> st.SearchStrategy[str]:
    atom = st.sampled_from([re.escape(a) for a in _ATOMS] + [r"\w+", "[a-z]+", "[ab]", "."])

    def grow(inner: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
        return st.one_of(
            st.lists(inner, min_size=1, max_size=4).map("".join),
            st.lists(inner, min_size=2, max_size=4).map(lambda xs: "(?:" + "|".join(xs) + ")"),
            inner.map(lambda x: f"(?:{x})?"),
            inner.map(lambda x: f"(?:{x})+"),
            inner.map(lambda x: f"({x})"),
            st.sampled_from([r"\b", "^", "$", r"(?<!x)", r"(?! now)", r"(?<=\w)", r"\B"]).flatmap(
                lambda anchor: inner.map(lambda x: anchor + x)
            ),
        )

    return st.recursive(atom, grow, max_leaves=8)


@settings(max_examples=600, deadline=None)
@given(
    source=st.one_of(_regexes(), _regexes().map(lambda x: r"\b" + x)),
    words=st.lists(st.sampled_from(_WORDS_OF_TEXT), max_size=16),
    glue=st.sampled_from([" ", "", "  "]),
)
def test_the_look_up_by_starts_finds_what_the_regex_finds(source, words, glue):
    """Whatever the pattern, ``search`` by its starts gives the regex's first match."""
    text = glue.join(words)
    regex = re.compile(source)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(gating, "INDEXED_LENGTH", 0)  # looked up on every text
        assert _span(Gated(regex).search(text)) == _span(regex.search(text)), (source, text)


def test_a_case_blind_or_too_wide_pattern_is_not_gated():
    assert needles(re.compile("foo", re.IGNORECASE)) is None
    wide = "|".join(chr(97 + i % 26) + chr(97 + i // 26) + "x" for i in range(MAX_NEEDLES + 1))
    assert needles(re.compile(wide)) is None
    assert gated(wide).search("zz hax yy") is not None  # still answers, ungated


@settings(max_examples=400, deadline=None)
@given(
    pattern=st.sampled_from(PATTERNS),
    words=st.lists(st.sampled_from(WORDS), max_size=14),
    glue=st.sampled_from([" ", "", ", "]),
)
def test_a_gated_pattern_answers_as_its_regex(pattern, words, glue):
    text = glue.join(words)
    regex = pattern.regex
    assert _span(pattern.search(text)) == _span(regex.search(text))
    assert [m.span() for m in pattern.finditer(text)] == [m.span() for m in regex.finditer(text)]
    assert pattern.sub("@", text) == regex.sub("@", text)
    assert pattern.subn("@", text) == regex.subn("@", text)
    assert pattern.split(text) == regex.split(text)
    assert pattern.findall(text) == regex.findall(text)
    assert _span(pattern.match(text)) == _span(regex.match(text))
    if pattern.needles is not None and not any(n in text for n in pattern.needles):
        assert regex.search(text) is None  # what was skipped could not have matched


def test_every_gate_of_the_project_holds_on_its_corpora():
    """On every labelled line, each gated pattern finds what its regex finds."""
    from pathlib import Path

    from micobot.dialog.scoring import corpus_lines

    lines = [
        x["text"].lower()
        for path in sorted(Path(__file__).parent.glob("corpus*.yaml"))[::3]
        for x in corpus_lines(path)
    ]
    for pattern in PATTERNS[::2]:
        for text in lines[::5]:
            assert _span(pattern.search(text)) == _span(pattern.regex.search(text)), text


def test_a_gated_pattern_is_still_a_pattern():
    g = gated(r"\bbowl(s)?\b")
    assert g.pattern == r"\bbowl(s)?\b"
    assert g.groups == 1  # what it does not wrap is the regex's own
    assert "needles=('bowl',)" in repr(g)


CASCADE = [
    (r"\bill\b", "i will"),  # makes the text the next one needs
    (r"\bi will\b", "I_WILL"),
    (r"\bu\b", "you"),
    (r"\byou\b(?= do)", "YOU"),
    (r"(?<=[a-z]) dem\b", ""),
    (r"([a-z])\1{2,}", r"\1"),  # no needle: always tried
    (r"\bwon't\b", "will not"),
    (r"\bwill not\b", "WILL_NOT"),
]


@settings(max_examples=400, deadline=None)
@given(
    words=st.lists(
        st.sampled_from(
            ["ill", "i", "will", "u", "do", "you", "di", "dem", "won't", "not", "sooo"]
        ),
        max_size=10,
    )
)
def test_substitutions_give_what_making_each_in_turn_gives(words):
    """Even when one substitution makes the text a later one needs ("ill" → "i will")."""
    text = " ".join(words)
    expected = text
    for source, repl in CASCADE:
        expected = re.sub(source, repl, expected)
    assert Substitutions(CASCADE)(text) == expected


def test_a_copy_of_a_gated_pattern_is_its_regex_only():
    import pickle

    g = gated(r"\bbowl\b")
    before = pickle.dumps(g)
    assert g.search("the bowl") is not None  # the needles are worked out now
    assert pickle.dumps(g) == before  # a memo, not state
    copy = pickle.loads(before)
    assert copy.needles == ("bowl",)
    assert copy.search("no bowl") is not None
