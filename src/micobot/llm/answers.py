"""What each language-model part must answer, as pydantic models, and how answers are read.

Every answer is checked here before anything uses it; a failed check raises
:class:`~micobot.llm.client.AnswerError` with a reason the model is shown on its retry.
"""

from __future__ import annotations

import re
from typing import TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from micobot.dialog.acts import HumanAct
from micobot.llm.client import AnswerError, extract_json

M = TypeVar("M", bound=BaseModel)

MAX_LINE = 300


class _Answer(BaseModel):
    model_config = ConfigDict(extra="ignore")


class ParseAnswer(_Answer):
    act: HumanAct
    robot_steps: list[int] = Field(default_factory=list)
    human_steps: list[int] = Field(default_factory=list)
    confidence: float = Field(default=1.0, ge=0.0, le=1.0, allow_inf_nan=False)


class LineAnswer(_Answer):
    say: str


class HelpAnswer(_Answer):
    p_help: float = Field(ge=0.0, le=1.0, allow_inf_nan=False)


class AllocationAnswer(_Answer):
    allocation: str


class CostsAnswer(_Answer):
    seconds: list[float]


def read(model: type[M], text: str) -> M:
    """``text``'s JSON object as ``model``.

    Raises:
        AnswerError: naming the first field that is missing or wrong.
    """
    data = extract_json(text)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "the object"
        raise AnswerError(f"{where}: {first['msg']}") from None


_CODE = re.compile(r"```|[{}<>]|\bdef |\bimport ")


def spoken_line(text: str) -> str:
    """A line someone can say: one short piece of plain text.

    Raises:
        AnswerError: for an empty line, one too long, or one holding code or markup.
    """
    line = " ".join(read(LineAnswer, text).say.split())
    if not line:
        raise AnswerError("say is empty")
    if len(line) > MAX_LINE:
        raise AnswerError(f"say has {len(line)} characters; keep it under {MAX_LINE}")
    if _CODE.search(line):
        raise AnswerError("say holds code or markup; write plain words")
    return line


def steps_in_range(steps: list[int], n: int, allowed_from: int, also: set[int]) -> tuple[int, ...]:
    """1-based step numbers as sorted 0-based indices, each a step that is not yet done.

    Raises:
        AnswerError: for a number that is no step, or one already done.
    """
    out = set()
    for s in steps:
        if not 1 <= s <= n:
            raise AnswerError(f"step {s} does not exist: the steps are 1 to {n}")
        if s - 1 < allowed_from and s - 1 not in also:
            raise AnswerError(f"step {s} is already done: the next step is {allowed_from + 1}")
        out.add(s - 1)
    return tuple(sorted(out))
