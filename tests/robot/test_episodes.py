"""Episodes through a robot driver in its own process: ``micobot robot sim`` and
``micobot run --robot``, over a real socket (docs/robot.md)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from mcap.reader import make_reader

from tests.clirun import micobot
from tests.robot.driver import sim_driver

# Every step the robot may do whose failure it can recover from (pour_package's step 5, the
# pour, ends the episode when it fails, and a step cancelled at its deadline has failed).
ALL_ROBOT_STEPS = ("--hang-step", "1", "--hang-step", "2", "--hang-step", "3")


def run_json(*args: str) -> dict[str, Any]:
    out = micobot("run", "--json", "--p-help", "0.9", *args, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "Traceback" not in out.stderr, out.stderr
    data: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    return data


def jsonl(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_a_helpful_person_and_the_robot_get_the_task_done_over_the_socket(tmp_path):
    log, mcap = tmp_path / "episode.jsonl", tmp_path / "episode.mcap"
    with sim_driver() as driver:
        data = run_json("--robot", driver.url, "--log", str(log), "--mcap", str(mcap))
        printed = driver.output()
    assert data["success"] is True
    assert data["robot_timeouts"] == 0
    robot_steps = sorted(
        e["step"]
        for r in jsonl(log)[1:-1]
        for e in r["events"]
        if e["speaker"] == "robot" and e["kind"] == "do"
    )
    assert robot_steps
    # every step the robot did went through the driver, and came back a success
    executed = sorted(
        int(line.split("step ")[1].split()[0]) for line in printed if "execute" in line
    )
    assert executed == robot_steps
    assert sum("outcome" in line and "success" in line for line in printed) == len(robot_steps)
    # its words went to the robot's speaker
    said = [line.removeprefix("say: ") for line in printed if line.startswith("say: ")]
    robot_lines = [d["text"] for d in data["dialog"] if d["speaker"] == "robot"]
    assert said == robot_lines

    # the MCAP file, read back with the mcap reader, holds every turn and every line
    with mcap.open("rb") as handle:
        reader = make_reader(handle)
        messages = [
            (channel.topic, schema.name if schema else "", json.loads(message.data))
            for schema, channel, message in reader.iter_messages(log_time_order=False)
        ]
        index = reader.get_summary()
    assert index is not None
    schemas = {s.name: s.encoding for s in index.schemas.values()}
    turns = [m for topic, _, m in messages if topic == "/turn"]
    assert [t["turn"] for t in turns] == list(range(1, data["turns"] + 1))
    doing = [t for t in turns if t["action"]["move"] == "do_next"]
    assert len(doing) == len(robot_steps)  # no failures with this seed: one call a step
    logged = {r["turn"]: r for r in jsonl(log) if r.get("turn")}
    for t in turns:
        assert t["p_help"] == logged[t["turn"]]["p_help"]
        assert t["allocation"] == logged[t["turn"]]["allocation"]
    dialog = [m["message"] for topic, _, m in messages if topic == "/dialog"]
    assert dialog == [d["text"] for d in data["dialog"]]
    assert {topic for topic, _, _ in messages} >= {"/robot/protocol", "/tf", "/frames", "/summary"}
    assert schemas["foxglove.Log"] == "jsonschema"
    assert {"foxglove.FrameTransforms", "foxglove.CompressedImage"} <= set(schemas)
    sent = [
        m["message"]["type"]
        for t, _, m in messages
        if t == "/robot/protocol" and m["direction"] == "sent"
    ]
    assert sent.count("execute") == len(robot_steps)
    summary = [m for topic, _, m in messages if topic == "/summary"]
    assert summary == [{k: v for k, v in data.items() if k != "dialog"}]


def test_a_ten_second_hang_is_cancelled_at_the_deadline_and_counted(tmp_path):
    log = tmp_path / "episode.jsonl"
    with sim_driver(*ALL_ROBOT_STEPS, "--hang-s", "10") as driver:
        started = time.monotonic()
        data = run_json("--robot", driver.url, "--robot-deadline", "0.5", "--log", str(log))
        took = time.monotonic() - started
        printed = driver.output()
    assert took < 10.0  # it did not wait the hang out
    assert data["robot_timeouts"] >= 1
    assert any(line.startswith("cancel ") and "timed out after 0.5 s" in line for line in printed)
    assert any("outcome" in line and "cancelled" in line for line in printed)
    fails = [e for r in jsonl(log)[1:-1] for e in r["events"] if e["kind"] == "fail"]
    assert any("timed out after 0.5 s" in e["text"] for e in fails)
    assert data["success"] is True  # each step hangs once: the retries go through


def test_killing_the_driver_mid_step_ends_the_episode_with_a_complete_log(tmp_path):
    log, mcap = tmp_path / "episode.jsonl", tmp_path / "episode.mcap"
    with sim_driver(*ALL_ROBOT_STEPS, "--hang-s", "60") as driver:
        env = {**os.environ, "COLUMNS": "200", "NO_COLOR": "1"}
        run = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "micobot",
                "run",
                "--json",
                "--robot",
                driver.url,
                "--log",
                str(log),
                "--mcap",
                str(mcap),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        driver.wait_for("hanging on step")
        driver.process.kill()
        out, err = run.communicate(timeout=30)
    assert run.returncode == 0, err
    data = json.loads(out.strip().splitlines()[-1])
    assert data["termination"] == "robot_lost"
    assert data["success"] is False
    assert "robot lost:" in err
    records = jsonl(log)
    assert records[-1]["summary"]["termination"] == "robot_lost"
    assert [r["turn"] for r in records[1:-1]] == list(range(1, data["turns"] + 1))
    last = records[-2]["events"][-1]
    assert last["kind"] == "fail"
    assert "robot driver lost" in last["text"]
    with mcap.open("rb") as handle:
        topics = [c.topic for _, c, _ in make_reader(handle).iter_messages()]
    assert topics.count("/turn") == data["turns"]
    assert topics[-1] == "/summary"


def test_a_step_the_robot_saw_the_person_do_is_not_done_again(tmp_path):
    log = tmp_path / "episode.jsonl"
    with sim_driver("--person-does", "2") as driver:
        data = run_json("--robot", driver.url, "--log", str(log))
        printed = driver.output()
    assert "world: the person did step 2" in printed
    executed = [line for line in printed if line.startswith("execute")]
    assert executed
    assert not any(": step 2 " in line for line in executed)
    assert data["seen_by_robot"] == 1
    done = [e for r in jsonl(log)[1:-1] for e in r["events"] if e["kind"] == "do"]
    seen = [e for e in done if e["step"] == 2]
    assert seen == [seen[0]]
    assert seen[0]["speaker"] == "human"
    assert seen[0]["text"].endswith("(seen by the robot)")
    assert data["success"] is True


def test_a_dropped_connection_is_a_lost_robot(tmp_path):
    with sim_driver("--drop-after", "2") as driver:
        data = run_json("--robot", driver.url)
    assert data["termination"] == "robot_lost"
    assert data["steps_completed"] >= 1


def test_no_driver_at_the_address_is_a_clear_error():
    out = micobot("run", "--robot", "ws://127.0.0.1:9", "--robot-deadline", "1")
    assert out.returncode == 2
    assert "cannot reach the robot driver at ws://127.0.0.1:9" in out.stderr
    assert "micobot robot sim" in out.stderr
    assert "Traceback" not in out.stderr


def test_chat_sends_the_steps_and_the_words_through_the_robot(tmp_path):
    import pexpect

    log, mcap = tmp_path / "chat.jsonl", tmp_path / "chat.mcap"
    with sim_driver() as driver:
        args = ["-m", "micobot", "chat", "--seed", "0", "--log", str(log)]
        child = pexpect.spawn(
            sys.executable,
            [*args, "--robot", driver.url, "--mcap", str(mcap)],
            encoding="utf-8",
            timeout=60,
            env={**os.environ, "COLUMNS": "200", "NO_COLOR": "1"},
        )
        for _ in range(20):
            if child.expect(["you> ", pexpect.EOF]) == 1:
                break
            child.sendline("ok, I will do that")
        child.close()
        printed = driver.output()
    records = jsonl(log)
    assert records[-1]["summary"]["success"] is True
    robot_lines = [
        e["text"]
        for r in records
        for e in r.get("events", [])
        if e["speaker"] == "robot" and e["kind"] == "say"
    ]
    assert robot_lines
    assert [line.removeprefix("say: ") for line in printed if line.startswith("say: ")] == (
        robot_lines
    )
    robot_did = [
        e["step"]
        for r in records
        for e in r.get("events", [])
        if e["speaker"] == "robot" and e["kind"] == "do"
    ]
    assert [int(x.split("step ")[1].split()[0]) for x in printed if x.startswith("execute")] == (
        robot_did
    )
    from micobot.recording import read_messages

    turns = [m for t, _, m in read_messages(mcap) if t == "/turn"]
    assert [t["turn"] for t in turns] == list(range(1, records[-1]["summary"]["turns"] + 1))


def test_ctrl_c_at_the_terminal_cancels_the_step_in_flight_and_the_episode_goes_on(tmp_path):
    import pexpect

    log = tmp_path / "episode.jsonl"
    with sim_driver("--hang-step", "1", "--hang-s", "60") as driver:
        child = pexpect.spawn(
            sys.executable,
            ["-m", "micobot", "run", "--robot", driver.url, "--log", str(log), "--p-help", "0.9"],
            encoding="utf-8",
            timeout=60,
            env={**os.environ, "COLUMNS": "200", "NO_COLOR": "1"},
        )
        driver.wait_for("hanging on step")
        child.sendintr()
        driver.wait_for("outcome 1: cancelled")
        child.expect(pexpect.EOF)
        child.close()
    summary = jsonl(log)[-1]["summary"]
    assert summary["robot_cancelled"] == 1
    blocked = [e for r in jsonl(log)[1:-1] for e in r["events"] if e["kind"] == "blocked"]
    assert "cancelled by the operator (Ctrl-C)" in blocked[0]["text"]
    assert summary["success"] is True


def test_chat_hears_the_person_through_the_robots_microphone(tmp_path):
    import pexpect

    log = tmp_path / "chat.jsonl"
    with sim_driver("--person-says", "ok, I will do that") as driver:
        args = ["-m", "micobot", "chat", "--seed", "0", "--log", str(log), "--robot", driver.url]
        child = pexpect.spawn(
            sys.executable,
            [*args, "--listen-s", "0.3"],
            encoding="utf-8",
            timeout=60,
            env={**os.environ, "COLUMNS": "200", "NO_COLOR": "1"},
        )
        child.expect(pexpect.EOF)  # nobody types: the person speaks, or is silent
        output = child.before or ""
        child.close()
        printed = driver.output()
    assert "(heard on the robot) ok, I will do that" in output
    records = jsonl(log)
    assert records[-1]["summary"]["success"] is True
    human = [
        e["text"]
        for r in records
        for e in r.get("events", [])
        if e["speaker"] == "human" and e["kind"] == "say"
    ]
    assert human
    assert set(human) == {"ok, I will do that"}
    assert printed.count("heard: ok, I will do that") == len(human)
    assert records[-1]["summary"]["human_steps"] >= 1
