"""Typed constraints: their text form, the dialog's constraint set, and compilation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from micobot.agent import Agent
from micobot.constraints import (
    CONSTRAINT_SYNTAX,
    Assign,
    AtMost,
    Bundle,
    Constraint,
    ConstraintSet,
    Forbid,
    check_steps,
    compile_constraints,
    parse_constraint,
    plan_bundles,
)
from micobot.errors import ConstraintError
from micobot.taskfile import load_task

R, H = Agent.ROBOT, Agent.HUMAN


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("4=H", Assign(3, H)),
        ("1 = r", Assign(0, R)),
        ("2=robot", Assign(1, R)),
        ("3!=R", Forbid(2, R)),
        ("H<=2", AtMost(H, 2)),
        ("human <= 0", AtMost(H, 0)),
        ("H<=1@3-5,8", AtMost(H, 1, frozenset({2, 3, 4, 7}))),
        ("2-4 together", Bundle(1, 3, said_at=0)),
        ("2-4", Bundle(1, 3, said_at=0)),
    ],
)
def test_parse_constraint(text, expected):
    assert parse_constraint(text) == expected


@pytest.mark.parametrize("text", ["4=H", "3!=R", "H<=2", "R<=1@2,4-5", "2-4 together"])
def test_text_form_round_trips(text):
    assert str(parse_constraint(text)) == text


@pytest.mark.parametrize(
    ("text", "named", "fix"),
    [
        ("", "''", CONSTRAINT_SYNTAX),
        ("4", "'4'", CONSTRAINT_SYNTAX),
        ("4=X", "'4=X'", "use R (robot) or H (human)"),
        ("0=H", "'0=H'", "numbered from 1"),
        ("H<=", "'H<='", CONSTRAINT_SYNTAX),
        ("H<=1@0", "'H<=1@0'", "numbered from 1"),
        ("H<=1@5-3", "'H<=1@5-3'", "numbered from 1"),
        ("3-1", "bundle 3-1", "the range is empty"),
        ("robot do 4", "'robot do 4'", CONSTRAINT_SYNTAX),
        ("0-2", "'0-2'", "numbered from 1"),
    ],
)
def test_bad_constraint_text_says_what_is_accepted(text, named, fix):
    with pytest.raises(ConstraintError) as exc:
        parse_constraint(text)
    assert named in str(exc.value)
    assert fix in str(exc.value)


_AGENTS = st.sampled_from(list(Agent))
_STEPS = st.integers(0, 120)
# hard and reason have no text form: the strategy leaves them at the defaults the parser uses,
# and said_at, which the parser takes as an argument, is drawn separately. A scope of no
# steps (at_most(H, k, []) in allocation code) has no text form either: "H<=1@" is rejected.
_SCOPES = st.none() | st.frozensets(_STEPS, min_size=1, max_size=8)
_CONSTRAINTS = st.one_of(
    st.builds(Assign, _STEPS, _AGENTS),
    st.builds(Forbid, _STEPS, _AGENTS),
    st.builds(AtMost, _AGENTS, st.integers(0, 120), _SCOPES),
    st.tuples(_STEPS, st.integers(0, 6)).map(lambda t: Bundle(t[0], t[0] + t[1])),
)


@given(constraint=_CONSTRAINTS, said_at=st.integers(-1, 500))
def test_every_constraint_reads_back_from_its_text_form(constraint, said_at):
    constraint = dataclasses.replace(constraint, said_at=said_at)
    assert parse_constraint(str(constraint), said_at=said_at) == constraint


# Text in the shape of the syntax, so that about half of it parses (arbitrary text never
# does), with bad agents, step 0 and reversed ranges among it.
_NEAR_SYNTAX = st.one_of(
    st.from_regex(r"\s?\d{1,3}\s?!?=\s?(h|r|H|R|human|robot|Robot|x)\s?", fullmatch=True),
    st.from_regex(
        r"\s?(H|r|human|Robot|x)\s?<=\s?\d{1,3}"
        r"(\s?@\s?\d{1,2}(-\d{1,2})?(,\s?\d{1,2}(-\d{1,2})?){0,2})?\s?",
        fullmatch=True,
    ),
    st.from_regex(r"\s?\d{1,3}\s?-\s?\d{1,3}(\s?together)?\s?", fullmatch=True),
)


@settings(max_examples=300)
@given(st.text(max_size=40) | _NEAR_SYNTAX)
def test_any_text_parses_to_its_normal_form_or_raises_constraint_error(text):
    """Every refusal is a ConstraintError (the CLI turns those into a message, anything else
    into a traceback), and whatever is accepted, however spaced or spelt ("1 = r"), reads back
    the same from its text form."""
    try:
        constraint = parse_constraint(text)
    except ConstraintError:
        return
    assert parse_constraint(str(constraint)) == constraint


def test_said_at_is_kept():
    assert parse_constraint("4=H", said_at=7).said_at == 7


def test_newest_word_on_a_step_replaces_the_old():
    s = ConstraintSet([Assign(2, H, said_at=0), Forbid(3, R, said_at=1)])
    s = s.add(Assign(2, R, said_at=2))
    assert [str(c) for c in s] == ["4!=R", "3=R"]


def test_hard_constraints_are_never_superseded():
    s = ConstraintSet([Forbid(3, R, hard=True)]).add(Assign(3, R, said_at=5))
    assert len(s) == 2


def test_new_limit_over_the_same_steps_replaces_the_old():
    s = ConstraintSet([AtMost(H, 3), AtMost(H, 1, frozenset({1, 2}))]).add(AtMost(H, 2))
    assert sorted(str(c) for c in s) == ["H<=1@2-3", "H<=2"]


def test_sets_are_values():
    s = ConstraintSet([Assign(0, H)])
    t = s.add(Assign(1, R))
    assert len(s) == 1
    assert len(t) == 2


def test_plan_bundles_and_untie():
    task = load_task("pour_package")
    bundles = plan_bundles(task)
    assert bundles == [Bundle(0, 1), Bundle(2, 3)]  # the single-step abstract step needs none
    s = ConstraintSet.for_task(task).untie(task.bundles[1])
    assert list(s) == [Bundle(0, 1)]
    assert list(ConstraintSet.for_task(task, hierarchy=False)) == []


def test_compile_masks_and_bundles():
    c = compile_constraints([Assign(0, H), Forbid(2, R), Bundle(3, 5)], 7)
    assert c.allowed.tolist() == [[False, True], [True, True], [False, True]] + [[True, True]] * 4
    assert c.same_as_prev.tolist() == [False, False, False, False, True, True, False]


def test_compile_mid_plan_ignores_done_steps_and_binds_straddling_bundles():
    constraints: list[Constraint] = [Assign(0, H), Bundle(1, 3), AtMost(H, 1, frozenset({0, 1, 4}))]
    unknown = compile_constraints(constraints, 6, first=2)
    known = compile_constraints(constraints, 6, first=2, last_doer=R)
    assert unknown.allowed.shape == (4, 2)
    assert unknown.allowed.all()
    assert unknown.same_as_prev.tolist() == [False, True, False, False]
    assert known.same_as_prev.tolist() == [True, True, False, False]
    # Only step 5 (index 4) is left in the limit's scope: one step, limit one: no budget.
    assert unknown.budgets == ()


def test_satisfied():
    c = compile_constraints([Forbid(0, R), Bundle(1, 2), AtMost(H, 2)], 4)
    assert c.satisfied((H, R, R, R))
    assert not c.satisfied((R, R, R, R))  # step 1 may not go to the robot
    assert not c.satisfied((H, R, H, R))  # the bundle is split
    assert not c.satisfied((H, H, H, R))  # three human steps
    assert c.satisfied((H, R, R, H))
    first = compile_constraints([Bundle(0, 2)], 4, first=1, last_doer=H)
    assert first.satisfied((H, H, R), last_doer=H)
    assert not first.satisfied((R, R, R), last_doer=H)


def test_budget_scope_masks():
    c = compile_constraints([AtMost(H, 1, frozenset({1, 3}))], 5)
    (budget,) = c.budgets
    assert budget.agent is H
    assert budget.count == 1
    assert np.flatnonzero(budget.scope).tolist() == [1, 3]


def test_check_steps_names_the_range():
    check_steps([Assign(4, H), Bundle(0, 4), AtMost(H, 1, frozenset({4}))], 5)
    for bad in (Assign(5, H), Bundle(3, 5), AtMost(H, 1, frozenset({9}))):
        with pytest.raises(ConstraintError, match="steps 1 to 5"):
            check_steps([bad], 5)


def test_negative_limit_is_rejected():
    with pytest.raises(ConstraintError):
        AtMost(H, -1)
