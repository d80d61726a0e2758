"""Plain data, the only values that cross between a program and the planner, and its codec.

Plain data is ``None``, booleans, integers, floats, strings, and lists, tuples and dicts of
those (dict keys are scalars), nested at most :data:`MAX_DATA_DEPTH` deep. Checking copies
it with exact builtin types, so no subclass, view or object with behaviour of its own ever
reaches the other side, and charges it to a size budget as it goes.

The codec is :mod:`pickle` with every global refused: such a pickle can build only the
builtin containers and scalars, never call anything, and what it builds is checked again.
"""

from __future__ import annotations

import io
import pickle
from typing import TypeAlias

Scalar: TypeAlias = bool | int | float | str | None
PlainData: TypeAlias = (
    Scalar | list["PlainData"] | tuple["PlainData", ...] | dict[Scalar, "PlainData"]
)
"""JSON-like values, with tuples kept apart from lists."""

MAX_DATA_DEPTH = 5
"""How deeply containers may nest: ``[[[[[0]]]]]`` is as deep as it gets."""

_SCALAR_TYPES = (type(None), bool, int, float, str)


class NotPlainData(Exception):
    """A value is not plain data (internal: the sandbox turns it into a fault or a TypeError)."""


class TooLarge(Exception):
    """Plain data over its size budget (internal, like :class:`NotPlainData`)."""


class ByteBudget:
    """What is left of a size budget, in approximate bytes.

    A string costs its length plus one, an integer its bytes, any other scalar 8, a
    container 2 plus its items: close to the pickled size, and cheap to count.
    """

    __slots__ = ("left",)

    def __init__(self, budget: int) -> None:
        self.left = budget

    def spend(self, amount: int) -> None:
        """Charge ``amount``.

        Raises:
            TooLarge: The budget is exhausted.
        """
        self.left -= amount
        if self.left < 0:
            raise TooLarge


def plain_copy(value: object, budget: ByteBudget, depth: int = 0) -> PlainData:
    """Copy plain data with exact builtin types, charging ``budget``.

    Args:
        value: What to copy.
        budget: The budget to charge.
        depth: How many containers enclose ``value`` already.

    Returns:
        A copy that shares no container with ``value``.

    Raises:
        NotPlainData: Something is not plain data or nests deeper than
            :data:`MAX_DATA_DEPTH` (which also stops cycles).
        TooLarge: The budget ran out.
    """
    kind = type(value)
    if kind is str:
        budget.spend(len(value) + 1)  # type: ignore[arg-type]
    elif kind is int:
        budget.spend(value.bit_length() // 8 + 1)  # type: ignore[attr-defined]
    elif value is None or kind is bool or kind is float:
        budget.spend(8)
    else:
        return _copy_container(value, budget, depth)
    return value  # type: ignore[return-value]  # exactly a bool, int, float, str or None


def _copy_container(value: object, budget: ByteBudget, depth: int) -> PlainData:
    # The scalars in a container are charged here, inline, in the order plain_copy would
    # charge them one call each (a program's inputs are mostly scalars, and two calls a
    # scalar were 4% of a bench episode: issue 19): the same copy, the same budget left
    # and the same error at the same item (tests/program/test_plaindata.py).
    kind = type(value)
    if kind is not list and kind is not tuple and kind is not dict:
        raise NotPlainData(f"a {kind.__name__} is not plain data")
    if depth >= MAX_DATA_DEPTH:
        raise NotPlainData(f"containers nest more than {MAX_DATA_DEPTH} deep")
    budget.spend(2)
    inner = depth + 1
    if kind is dict:
        copy: dict[Scalar, PlainData] = {}
        for key, item in value.items():  # type: ignore[attr-defined]
            if type(key) not in _SCALAR_TYPES:
                raise NotPlainData(f"a dict key of type {type(key).__name__} is not plain data")
            plain_copy(key, budget, inner)  # to charge it: a scalar is its own copy
            item_kind = type(item)
            if item_kind is str:
                budget.left -= len(item) + 1
            elif item_kind is int:
                budget.left -= item.bit_length() // 8 + 1
            elif item is None or item_kind is bool or item_kind is float:
                budget.left -= 8
            else:
                copy[key] = _copy_container(item, budget, inner)
                continue
            if budget.left < 0:
                raise TooLarge
            copy[key] = item
        return copy
    items: list[PlainData] = []
    for item in value:  # type: ignore[attr-defined]
        item_kind = type(item)
        if item_kind is str:
            budget.left -= len(item) + 1
        elif item_kind is int:
            budget.left -= item.bit_length() // 8 + 1
        elif item is None or item_kind is bool or item_kind is float:
            budget.left -= 8
        else:
            items.append(_copy_container(item, budget, inner))
            continue
        if budget.left < 0:  # ByteBudget.spend, inline
            raise TooLarge
        items.append(item)
    return items if kind is list else tuple(items)


def dumps(value: object) -> bytes:
    """Encode a message (of plain data, or of the sandbox's own tuples of it)."""
    return pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)


class _NoGlobals(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> object:
        raise pickle.UnpicklingError(f"refused to load the global {module}.{name}")

    def persistent_load(self, pid: object) -> object:
        raise pickle.UnpicklingError("refused a persistent id")


def loads(data: bytes) -> object:
    """Decode a message without ever calling or importing anything.

    Raises:
        NotPlainData: The bytes are not a pickle of builtin containers and scalars.
    """
    try:
        return _NoGlobals(io.BytesIO(data)).load()
    except Exception as exc:  # a malformed pickle can raise almost anything
        raise NotPlainData(f"undecodable message ({type(exc).__name__})") from None
