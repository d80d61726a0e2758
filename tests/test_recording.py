"""Episodes recorded as MCAP: every turn and line is there, under Foxglove's schemas, and a
recording cut short keeps what came before the cut."""

from __future__ import annotations

import io
import json
from pathlib import Path

from mcap.reader import make_reader

from micobot.people import make_person
from micobot.recording import FOXGLOVE_SCHEMAS, McapRecorder, read_messages
from micobot.robot import AskForHelpPolicy
from micobot.sim import Collaboration, HumanProfile, layout_task, run_episode
from micobot.sim.render import Renderer
from micobot.taskfile import load_task
from micobot.world import World

TASK = load_task("pour_package")


def record(path: Path, seed: int, *, frames: bool = False) -> tuple[dict[str, object], str]:
    person = make_person("calibrated", HumanProfile(p_help=0.7))
    sim = Collaboration(TASK, layout_task(TASK), person)
    frame = Renderer(World(TASK), layout_task(TASK), 8).frame if frames else None
    log = io.StringIO()
    with McapRecorder(path, TASK, frame=frame, method="ask") as recorder:
        result = run_episode(sim, AskForHelpPolicy(TASK), seed, log=log, recorder=recorder)
    return result.summary, log.getvalue()


def test_every_turn_and_every_line_is_in_the_recording(tmp_path):
    path = tmp_path / "episode.mcap"
    summary, log = record(path, seed=3, frames=True)
    records = [json.loads(line) for line in log.splitlines()]
    with path.open("rb") as handle:
        reader = make_reader(handle)
        got = [
            (c.topic, s.name if s else "", s.encoding if s else "", c.message_encoding, m)
            for s, c, m in reader.iter_messages(log_time_order=False)
        ]
    turns = [json.loads(m.data) for topic, *_, m in got if topic == "/turn"]
    assert [t["turn"] for t in turns] == [r["turn"] for r in records[1:-1]]
    assert [t["allocation"] for t in turns] == [r["allocation"] for r in records[1:-1]]
    lines = [json.loads(m.data)["message"] for topic, *_, m in got if topic == "/dialog"]
    said = [e["text"] for r in records[:-1] for e in r["events"] if e["kind"] == "say"]
    assert lines == said
    assert len(lines) >= 1
    schema_of = {topic: (name, enc, menc) for topic, name, enc, menc, _ in got}
    assert schema_of["/dialog"] == ("foxglove.Log", "jsonschema", "json")
    assert schema_of["/tf"][0] == "foxglove.FrameTransforms"
    assert schema_of["/frames"][0] == "foxglove.CompressedImage"
    frames = [json.loads(m.data) for topic, *_, m in got if topic == "/frames"]
    assert len(frames) == len(turns) + 1
    assert frames[0]["format"] == "png"
    [last] = [json.loads(m.data) for topic, *_, m in got if topic == "/summary"]
    assert last == json.loads(json.dumps(summary))
    poses = [json.loads(m.data) for topic, *_, m in got if topic == "/tf"]
    robot = poses[-1]["transforms"][0]
    assert robot["child_frame_id"] == "robot"
    x, y = World(TASK).coordinates[turns[-1]["state"]["robot"]]
    assert (robot["translation"]["x"], robot["translation"]["y"]) == (x, y)


def test_the_log_messages_fill_the_fields_foxglove_reads():
    log = FOXGLOVE_SCHEMAS["foxglove.Log"]["properties"]
    assert set(log) == {"timestamp", "level", "message", "name", "file", "line"}


def test_a_recording_cut_short_keeps_every_turn_before_the_cut(tmp_path):
    path = tmp_path / "episode.mcap"
    record(path, seed=1)
    whole = read_messages(path)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    part = read_messages(cut)
    assert 0 < len(part) < len(whole)
    assert part == whole[: len(part)]
