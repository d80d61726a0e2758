"""Plain data: exact-type copies under a budget, and a codec that never calls anything."""

from __future__ import annotations

import os
import pickle
from collections.abc import Callable

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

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


def _one_call_a_value(value: object, budget: ByteBudget, depth: int = 0) -> object:
    """plain_copy as it was before its scalars were charged inline (issue 19): the
    reference the faster copy must agree with, copy, budget and error alike."""
    if type(value) is str:
        budget.spend(len(value) + 1)
        return value
    if type(value) is int:
        budget.spend(value.bit_length() // 8 + 1)
        return value
    if value is None or type(value) is bool or type(value) is float:
        budget.spend(8)
        return value
    if type(value) is not list and type(value) is not tuple and type(value) is not dict:
        raise NotPlainData(f"a {type(value).__name__} is not plain data")
    if depth >= MAX_DATA_DEPTH:
        raise NotPlainData(f"containers nest more than {MAX_DATA_DEPTH} deep")
    budget.spend(2)
    if type(value) is dict:
        copy = {}
        for key, item in value.items():
            if type(key) not in (type(None), bool, int, float, str):
                raise NotPlainData(f"a dict key of type {type(key).__name__} is not plain data")
            _one_call_a_value(key, budget, depth + 1)
            copy[key] = _one_call_a_value(item, budget, depth + 1)
        return copy
    items = [_one_call_a_value(item, budget, depth + 1) for item in value]
    return items if type(value) is list else tuple(items)


_SCALARS = (
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.floats(allow_nan=False)
    | st.text(max_size=12)
    | st.builds(Sneaky, st.text(max_size=3))
    | st.builds(bytes, st.binary(max_size=3))
)
_KEYS = st.none() | st.booleans() | st.integers(-5, 5) | st.text(max_size=4) | st.just((1,))
_VALUES = st.recursive(
    _SCALARS,
    lambda inner: (
        st.lists(inner, max_size=5)
        | st.lists(inner, max_size=5).map(tuple)
        | st.dictionaries(_KEYS, inner, max_size=4)
    ),
    max_leaves=40,
)


@settings(max_examples=400, deadline=None)
@given(value=_VALUES, budget=st.integers(0, 400), depth=st.integers(0, 3))
def test_the_inline_copy_is_the_one_call_a_value_copy(value: object, budget: int, depth: int):
    """Any value (sneaky subclasses, bytes, unhashable-free odd keys, deep nesting), any
    budget: the same copy, the same bytes left, or the same error with the same message."""

    def outcome(copy: Callable[[object, ByteBudget, int], object]) -> tuple[object, ...]:
        left = ByteBudget(budget)
        try:
            got = copy(value, left, depth)
        except (NotPlainData, TooLarge) as exc:
            return (type(exc), str(exc), left.left)
        return (repr(got), _types(got), left.left)

    assert outcome(plain_copy) == outcome(_one_call_a_value)


def _types(value: object) -> object:
    if isinstance(value, dict):
        return (dict, [(type(k), _types(v)) for k, v in value.items()])
    if isinstance(value, list | tuple):
        return (type(value), [_types(v) for v in value])
    return type(value)
