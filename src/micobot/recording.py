"""Episodes recorded as MCAP, with Foxglove's well-known schemas, for robotics tools.

The ``mcap`` library writes the file; every message is JSON with a JSON Schema
(``jsonschema`` schema encoding, ``json`` message encoding), which Foxglove opens as it
opens protobuf or ROS 2 data: a channel whose schema is named ``foxglove.Log`` goes to the
Log panel, ``foxglove.FrameTransforms`` to the 3D panel, ``foxglove.CompressedImage`` to
the Image panel. Why not ``foxglove-sdk``: it writes the same schemas (as protobuf) but
is a compiled extension whose reader is the ``mcap`` library anyway; with JSON a test, a
notebook or ``jq`` reads a recording with nothing but ``mcap``. (docs/robot.md.)

Topics (log time: the wall clock when it happened; each message carries the episode's
own ``time_s`` too):

========================  =========================  =====================================
topic                     schema                     what
========================  =========================  =====================================
``/episode``              ``micobot.Episode``        the task, seed and method, at the start
``/dialog``               ``foxglove.Log``           each line said (``name``: the speaker)
``/events``               ``foxglove.Log``           each step done, failed or blocked
``/turn``                 ``micobot.Turn``           each turn: the action, p_H, allocation
``/tf``                   ``foxglove.FrameTransforms``  where the robot and person stand
``/frames``               ``foxglove.CompressedImage``  the grid, one PNG a turn (optional)
``/robot/protocol``       ``micobot.RobotMessage``   every protocol message, both ways
``/summary``              ``micobot.Summary``        the episode's metrics, at the end
========================  =========================  =====================================

Messages are written unchunked and flushed each turn, so a recording cut short (a killed
process) keeps every turn before the cut.
"""

from __future__ import annotations

import base64
import io
import json
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np
from mcap.writer import CompressionType, Writer

from micobot.interaction import Event, EventKind, Observation, RobotAction, TurnReport
from micobot.task import Task
from micobot.world import World, WorldState

_TIME = {
    "type": "object",
    "title": "time",
    "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer"}},
}
_VECTOR3 = {
    "type": "object",
    "properties": {k: {"type": "number"} for k in "xyz"},
}
_QUATERNION = {
    "type": "object",
    "properties": {k: {"type": "number"} for k in "xyzw"},
}
_FRAME_TRANSFORM = {
    "type": "object",
    "title": "foxglove.FrameTransform",
    "properties": {
        "timestamp": _TIME,
        "parent_frame_id": {"type": "string"},
        "child_frame_id": {"type": "string"},
        "translation": _VECTOR3,
        "rotation": _QUATERNION,
    },
}
FOXGLOVE_SCHEMAS: Mapping[str, dict[str, Any]] = {
    "foxglove.Log": {
        "type": "object",
        "title": "foxglove.Log",
        "description": "A log message",
        "properties": {
            "timestamp": _TIME,
            "level": {
                "title": "foxglove.LogLevel",
                "description": "0 UNKNOWN, 1 DEBUG, 2 INFO, 3 WARNING, 4 ERROR, 5 FATAL",
                "oneOf": [
                    {"title": t, "const": i}
                    for i, t in enumerate(("UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL"))
                ],
            },
            "message": {"type": "string"},
            "name": {"type": "string"},
            "file": {"type": "string"},
            "line": {"type": "integer", "minimum": 0},
        },
    },
    "foxglove.FrameTransforms": {
        "type": "object",
        "title": "foxglove.FrameTransforms",
        "properties": {"transforms": {"type": "array", "items": _FRAME_TRANSFORM}},
    },
    "foxglove.CompressedImage": {
        "type": "object",
        "title": "foxglove.CompressedImage",
        "properties": {
            "timestamp": _TIME,
            "frame_id": {"type": "string"},
            "data": {"type": "string", "contentEncoding": "base64"},
            "format": {"type": "string"},
        },
    },
}
"""Foxglove's well-known schemas that the recording uses, as JSON Schema (the fields we
fill; Foxglove matches a channel to a panel by the schema's name)."""

_OPEN = {"type": "object", "additionalProperties": True}
MICOBOT_SCHEMAS: Mapping[str, dict[str, Any]] = {
    "micobot.Episode": {
        **_OPEN,
        "title": "micobot.Episode",
        "properties": {
            "task": {"type": "string"},
            "seed": {"type": "integer"},
            "method": {"type": "string"},
            "robot": {"type": ["string", "null"]},
        },
    },
    "micobot.Turn": {
        **_OPEN,
        "title": "micobot.Turn",
        "description": "one turn, as the JSONL log records it, with the robot's action",
        "properties": {
            "turn": {"type": "integer"},
            "time_s": {"type": "number"},
            "action": {"type": ["object", "null"]},
            "next_step": {"type": "integer"},
            "state": {"type": "object"},
            "p_help": {"type": ["number", "null"]},
            "allocation": {"type": "string"},
        },
    },
    "micobot.RobotMessage": {
        **_OPEN,
        "title": "micobot.RobotMessage",
        "description": "a robot-protocol message (docs/robot.md), or a fault of the link",
        "properties": {
            "direction": {"enum": ["sent", "received", "fault"]},
            "message": {"type": ["object", "string"]},
        },
    },
    "micobot.Summary": {**_OPEN, "title": "micobot.Summary"},
}

_TOPICS = {
    "/episode": "micobot.Episode",
    "/dialog": "foxglove.Log",
    "/events": "foxglove.Log",
    "/turn": "micobot.Turn",
    "/tf": "foxglove.FrameTransforms",
    "/frames": "foxglove.CompressedImage",
    "/robot/protocol": "micobot.RobotMessage",
    "/summary": "micobot.Summary",
}
_LEVEL = {EventKind.SAY: 2, EventKind.DO: 2, EventKind.BLOCKED: 3, EventKind.FAIL: 4}


class McapRecorder:
    """Writes one episode (or several, one after another) to an MCAP file.

    Args:
        path: The file (created, or replaced).
        task: The task (for the agents' coordinates in ``/tf``).
        frame: Draws the state as an RGB array, for ``/frames`` (``None``: no pictures).
        method: The method's name, recorded in ``/episode``.
        robot: The robot's address, recorded in ``/episode``.

    Raises:
        OSError: when the file cannot be written.
    """

    def __init__(
        self,
        path: Path,
        task: Task,
        *,
        frame: Callable[[WorldState], np.ndarray] | None = None,
        method: str = "micobot",
        robot: str | None = None,
    ) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._file: IO[bytes] = path.open("wb")
        self._writer = Writer(self._file, use_chunking=False, compression=CompressionType.NONE)
        self._writer.start(profile="", library="micobot")
        self._lock = threading.Lock()
        self._world = World(task)
        self._task, self._frame, self._method, self._robot = task, frame, method, robot
        self._channels: dict[str, int] = {}
        self._sequence = 0
        schemas = {**FOXGLOVE_SCHEMAS, **MICOBOT_SCHEMAS}
        ids = {
            name: self._writer.register_schema(
                name=name, encoding="jsonschema", data=json.dumps(schemas[name]).encode()
            )
            for name in sorted(set(_TOPICS.values()))
        }
        for topic, schema in _TOPICS.items():
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding="json", schema_id=ids[schema]
            )
        self._closed = False

    # -- the episode's hooks (micobot.sim.runner.EpisodeRecorder) -------------------------

    def start(self, seed: int, events: Sequence[Event], state: WorldState) -> None:
        self._put(
            "/episode",
            {"task": self._task.name, "seed": seed, "method": self._method, "robot": self._robot},
        )
        self._events(events)
        self._pose(state, 0.0)
        self._picture(state)
        self._file.flush()

    def turn(
        self,
        observation: Observation,
        action: RobotAction | None,
        events: Sequence[Event],
        report: TurnReport,
    ) -> None:
        self._events(events)
        record: dict[str, Any] = {
            "turn": observation.turn,
            "time_s": round(observation.time_s, 3),
            "action": _action(action),
            "result": observation.last_result.value if observation.last_result else None,
            "next_step": observation.next_step + 1,
            "state": {
                "robot": observation.state.robot,
                "human": observation.state.human,
                "done_by": "".join(a.value if a else "." for a in observation.done_by),
            },
            **report.to_json(),
        }
        self._put("/turn", record)
        self._pose(observation.state, observation.time_s)
        self._picture(observation.state)
        self._file.flush()

    def finish(self, summary: Mapping[str, Any]) -> None:
        self._put("/summary", dict(summary))
        self._file.flush()

    # -- the robot link's tap (micobot.remote.Tap) --------------------------------------

    def protocol(self, direction: str, text: str) -> None:
        """Record a protocol message (or a fault of the link); thread-safe."""
        message: object
        try:
            message = json.loads(text) if direction != "fault" else text
        except ValueError:
            message = text
        self._put("/robot/protocol", {"direction": direction, "message": message})

    def close(self) -> None:
        """Write the index and close the file (safe to call twice)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._writer.finish()  # type: ignore[no-untyped-call]  # mcap's is untyped
            self._file.close()

    def __enter__(self) -> McapRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- helpers ------------------------------------------------------------------------

    def _events(self, events: Sequence[Event]) -> None:
        for e in events:
            topic = "/dialog" if e.kind is EventKind.SAY else "/events"
            message = e.text if e.kind is EventKind.SAY else f"{e.kind.value}: {e.text}"
            if e.step is not None:
                message = f"step {e.step + 1} {message}"
            self._put(
                topic,
                {
                    "timestamp": _stamp(time.time_ns()),
                    "level": _LEVEL[e.kind],
                    "message": message,
                    "name": e.speaker.value,
                    "file": e.act or e.kind.value,
                    "line": e.turn,
                },
            )

    def _pose(self, state: WorldState, time_s: float) -> None:
        stamp = _stamp(time.time_ns())
        transforms = []
        for child, site in (("robot", state.robot), ("human", state.human)):
            x, y = self._world.coordinates[site]
            transforms.append(
                {
                    "timestamp": stamp,
                    "parent_frame_id": "apartment",
                    "child_frame_id": child,
                    "translation": {"x": x, "y": y, "z": 0.0},
                    "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                }
            )
        self._put("/tf", {"transforms": transforms})

    def _picture(self, state: WorldState) -> None:
        if self._frame is None:
            return
        from PIL import Image

        buffer = io.BytesIO()
        Image.fromarray(self._frame(state)).save(buffer, format="png")
        self._put(
            "/frames",
            {
                "timestamp": _stamp(time.time_ns()),
                "frame_id": "apartment",
                "data": base64.b64encode(buffer.getvalue()).decode(),
                "format": "png",
            },
        )

    def _put(self, topic: str, message: Mapping[str, Any]) -> None:
        data = json.dumps(message, separators=(",", ":"), default=str).encode()
        with self._lock:
            if self._closed:
                return
            now = time.time_ns()
            self._sequence += 1
            self._writer.add_message(self._channels[topic], now, data, now, self._sequence)


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _action(action: RobotAction | None) -> dict[str, object] | None:
    if action is None:
        return None
    out: dict[str, object] = {"move": action.move.value}
    if action.step is not None:
        out["step"] = action.step + 1
    if action.utterance is not None:
        out["text"] = action.utterance.text
        out["act"] = action.utterance.act.value
    return out


def read_messages(path: Path) -> list[tuple[str, str, dict[str, Any]]]:
    """Every message of a recording, in the order written: ``(topic, schema name, JSON)``.

    Reads the records one by one (``mcap``'s stream reader), so a file cut short (a killed
    process: no index at its end) is read up to the cut.
    """
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    out: list[tuple[str, str, dict[str, Any]]] = []
    with path.open("rb") as handle:
        try:
            for record in StreamReader(handle, skip_magic=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    channels[record.id] = (record.topic, schemas.get(record.schema_id, ""))
                elif isinstance(record, Message) and record.channel_id in channels:
                    topic, schema = channels[record.channel_id]
                    out.append((topic, schema, json.loads(record.data)))
        except (McapError, ValueError):
            pass  # the cut: what came before it is whole
    return out
