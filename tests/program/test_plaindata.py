"""Plain data: exact-type copies under a budget, and a codec that never calls anything."""

from __future__ import annotations

import os
import pickle

import pytest

from micobot.program.plaindata import (
    MAX_DATA_DEPTH,
    ByteBudget,
    NotPlainData,
    TooLarge,
    dumps,
    loads,
    plain_copy,
)


def test_plain_data_is_copied_with_its_structure_and_shares_no_container():
    value = {"a": [1, 2.5, (None, True)], 3: "x", None: {"deep": [[[]]]}}
    copy = plain_copy(value, ByteBudget(10_000))
    assert copy == value
    assert type(copy) is dict
    assert copy["a"] is not value["a"]
    assert type(copy["a"][2]) is tuple  # type: ignore[index]


class Sneaky(str):
    def __reduce__(self):  # pragma: no cover - never reached
        return (os.system, ("true",))


@pytest.mark.parametrize(
    "value",
    [
        {1, 2},
        b"bytes",
        range(3),
        len,
        iter([1]),
        Sneaky("x"),
        {(1, 2): 3},
        [[[[[[0]]]]]],  # six levels
        1j,
        slice(1, 2),
    ],
    ids=repr,
)
def test_anything_else_is_not_plain_data(value):
    with pytest.raises(NotPlainData):
        plain_copy(value, ByteBudget(10_000))


def test_five_levels_of_nesting_are_plain_and_cycles_are_stopped():
    assert plain_copy([[[[[0]]]]], ByteBudget(100)) == [[[[[0]]]]]
    assert MAX_DATA_DEPTH == 5
    cycle: list[object] = []
    cycle.append(cycle)
    with pytest.raises(NotPlainData, match="nest more than 5"):
        plain_copy(cycle, ByteBudget(10_000))


def test_the_budget_is_charged_and_enforced():
    budget = ByteBudget(100)
    plain_copy("x" * 49, budget)
    assert budget.left == 50
    with pytest.raises(TooLarge):
        plain_copy(["y" * 30, "z" * 30], budget)
    with pytest.raises(TooLarge):
        plain_copy(2 ** (8 * 200), ByteBudget(100))  # a big integer costs its bytes


def test_the_codec_round_trips_plain_data_and_refuses_any_global():
    message = ("ok", [("assign", (1, "robot", [2.0], {"k": None}))])
    assert loads(dumps(message)) == message
    with pytest.raises(NotPlainData, match="undecodable"):
        loads(pickle.dumps(os.system))
    with pytest.raises(NotPlainData, match="undecodable"):
        loads(b"cos\nsystem\n(S'echo pwned'\ntR.")  # a classic protocol-0 exploit
    with pytest.raises(NotPlainData):
        loads(b"\x80\x05garbage")
