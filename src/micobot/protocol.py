"""The robot protocol: the messages micobot (the brain) and a robot's driver exchange.

Version 1. Every message is one JSON object in one WebSocket text frame, with its protocol
version ``v`` and its ``type``. The brain connects and says ``hello``; the driver answers
``hello``; then the brain sends ``execute`` (a plan step's primitive and its deadline),
``cancel`` and ``say``; the driver answers each ``execute`` with any number of
``progress`` and one ``outcome``, and sends ``world`` (what it perceives) and ``heard``
(speech recognised on the robot) whenever it has them. Both send ``heartbeat`` every
second or so; a side that hears nothing for a few heartbeats takes the link as lost.

These pydantic models are the protocol's one definition: :func:`json_schema` is the JSON
Schema printed in ``docs/robot.md`` (and by ``micobot robot schema``), and a test checks
that the two agree. Steps are 1-based in messages, as people and task files count them.
"""

from __future__ import annotations

import json
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from micobot.errors import ProtocolError

VERSION = 1
"""The protocol's version; a change that an old peer would misread bumps it."""

Seconds = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
Name = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$", max_length=64)]
MessageId = Annotated[str, Field(min_length=1, max_length=64)]


class _Message(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")
    v: Literal[1] = 1


class Hello(_Message):
    """First message of each side: who it is. The brain names the task; the driver
    answers with its own name (a driver for another task may refuse by closing)."""

    type: Literal["hello"] = "hello"
    role: Literal["brain", "driver"]
    name: str = Field(max_length=200)
    task: str | None = Field(None, max_length=200)
    heartbeat_s: Seconds = 1.0


class PrimitiveCall(BaseModel):
    """A skill and its arguments, as the task file writes them: ``pickplace(bowl, table)``."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    skill: Name
    args: tuple[Name, ...]


class Execute(_Message):
    """Brain → driver: do one plan step; answer with ``outcome`` before ``deadline_s``."""

    type: Literal["execute"] = "execute"
    id: MessageId
    step: int = Field(ge=1)
    primitive: PrimitiveCall
    text: str = Field(max_length=500, description="the step in words, for a log or a screen")
    travel_s: Seconds = Field(description="the brain's estimate of the driving")
    expected_s: Seconds = Field(description="the brain's estimate of the whole step")
    deadline_s: Seconds = Field(description="seconds from sending after which it is cancelled")


class Progress(_Message):
    """Driver → brain: an ``execute`` is under way."""

    type: Literal["progress"] = "progress"
    id: MessageId
    fraction: float = Field(ge=0.0, le=1.0)
    note: str = Field("", max_length=500)


class Flag(BaseModel):
    """One boolean state of a thing (``box`` ``open`` true)."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    entity: Name
    state: Name
    value: bool


class Seen(BaseModel):
    """What the robot perceives, in the task's names; each field is optional and what is
    left out is not known (the brain's forward model fills it in)."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    robot: Name | None = Field(None, description="the site the robot stands at")
    human: Name | None = Field(None, description="the site the person stands at")
    objects: dict[Name, Name] = Field(
        default_factory=dict, description="object -> what it rests on or in"
    )
    flags: tuple[Flag, ...] = ()
    done_by_human: tuple[Annotated[int, Field(ge=1)], ...] = Field(
        (), description="plan steps (1-based) the robot saw the person do"
    )


class Outcome(_Message):
    """Driver → brain: how an ``execute`` ended; ``changed`` is what the robot saw change
    (a step can half-work: the object moved but not to the goal)."""

    type: Literal["outcome"] = "outcome"
    id: MessageId
    status: Literal["success", "failure", "cancelled"]
    seconds: Seconds
    changed: Seen | None = None
    note: str = Field("", max_length=500)


class Cancel(_Message):
    """Brain → driver: stop an ``execute`` (its deadline passed, or the operator said so);
    the driver answers with its ``outcome`` (``cancelled``)."""

    type: Literal["cancel"] = "cancel"
    id: MessageId
    reason: str = Field("", max_length=500)


class World(Seen, _Message):
    """Driver → brain, at any time: what the robot perceives now."""

    type: Literal["world"] = "world"


class Heard(_Message):
    """Driver → brain: speech recognised on the robot's microphone."""

    type: Literal["heard"] = "heard"
    text: str = Field(max_length=2000)
    confidence: float | None = Field(None, ge=0.0, le=1.0)


class Say(_Message):
    """Brain → driver: speak ``text`` on the robot's speaker; ``act`` is its dialog act."""

    type: Literal["say"] = "say"
    text: str = Field(max_length=2000)
    act: str | None = Field(None, max_length=64)


class Heartbeat(_Message):
    """Either way: I am here. ``t`` is the sender's clock, in seconds."""

    type: Literal["heartbeat"] = "heartbeat"
    t: float = Field(allow_inf_nan=False)


Message = Annotated[
    Hello | Execute | Progress | Outcome | Cancel | World | Heard | Say | Heartbeat,
    Field(discriminator="type"),
]
"""Any message of the protocol."""

_ADAPTER: TypeAdapter[Message] = TypeAdapter(Message)


def parse(text: str | bytes) -> Message:
    """One message from its JSON text.

    Raises:
        ProtocolError: naming the field and what is wrong, for text that is not a message
            of this version.
    """
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise ProtocolError(f"not JSON: {exc}") from None
    if isinstance(data, dict) and data.get("v", VERSION) != VERSION:
        raise ProtocolError(
            f"protocol version {data.get('v')!r}, this micobot speaks {VERSION}: "
            "update the driver or micobot so that they match (docs/robot.md)"
        )
    try:
        return _ADAPTER.validate_python(data)
    except ValidationError as exc:
        problems = "; ".join(
            f"{'.'.join(str(p) for p in e['loc']) or 'message'}: {e['msg']}" for e in exc.errors()
        )
        raise ProtocolError(f"not a valid message: {problems}") from None


def dump(message: _Message) -> str:
    """The JSON text of a message (compact, ``None`` fields left out)."""
    return message.model_dump_json(exclude_none=True)


def json_schema() -> dict[str, Any]:
    """The protocol's JSON Schema (draft 2020-12), as printed in ``docs/robot.md``."""
    schema = _ADAPTER.json_schema()
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": f"micobot-robot-protocol-v{VERSION}",
        "title": f"micobot robot protocol, version {VERSION}",
        **schema,
    }
