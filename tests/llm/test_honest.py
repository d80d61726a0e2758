"""Honest fall-backs: a run or sweep that asks for the model checks its server first, and
an episode in which a part fell back is marked, counted and never reported as the method."""

from __future__ import annotations

import json
from pathlib import Path

from micobot.bench.metrics import summarise
from tests.clirun import micobot
from tests.llm.conftest import closed_port
from tests.llm.server import Faithful, Reply, serve
from tests.llm.test_cli import settings_file

BENCH = [
    "bench",
    "--task",
    "pour_package",
    "--methods",
    "llm",
    "--trials",
    "1",
    "--moods",
    "positive",
    "--p-help",
    "1",
    "--json",
]


def test_run_on_a_dead_server_stops_before_the_episode_with_a_clear_message():
    url = closed_port()
    out = micobot("run", "--engine", "llm", "--llm-base-url", url, "--llm-timeout", "1")
    assert out.returncode == 2
    assert url in out.stderr
    assert "--engine offline" in out.stderr
    assert "steps" not in out.stdout  # no episode was played


def test_run_whose_every_llm_answer_fell_back_exits_non_zero(tmp_path: Path):
    with serve(lambda body: Reply(status=500)) as server:  # it answers, but never usefully
        config = settings_file(tmp_path, server)
        out = micobot("run", "--engine", "llm", "--llm-config", config, "--json")
        allowed = micobot(
            "run", "--engine", "llm", "--llm-config", config, "--json", "--allow-fallback"
        )
    assert out.returncode == 3, out.stderr
    assert "--allow-fallback" in out.stderr
    summary = json.loads(out.stdout)
    assert summary["llm_fell_back"] is True
    assert summary["llm_calls"] == 0
    assert allowed.returncode == 0, allowed.stderr


def test_bench_with_the_llm_method_and_no_server_refuses_to_start(tmp_path: Path):
    out = micobot(*BENCH, "--llm-base-url", closed_port(), "--out", str(tmp_path / "b"))
    assert out.returncode == 2
    assert "cannot be used" in out.stderr
    assert not (tmp_path / "b" / "episodes.jsonl").exists()


def test_fallen_back_episodes_are_shown_apart_and_run_again_on_resume(tmp_path: Path, task):
    folder = tmp_path / "b"
    with serve(lambda body: Reply(status=500)) as broken:
        first = micobot(
            *BENCH, "--llm-config", settings_file(tmp_path, broken), "--out", str(folder)
        )
    assert first.returncode == 0, first.stderr
    data = json.loads(first.stdout)
    assert data["episodes_fell_back"] == 1
    assert set(data["people"]["calibrated"]["methods"]) == {"llm (fell back)"}
    assert "fell back" in first.stderr
    with serve(Faithful(task)) as healthy:
        again = micobot(
            *BENCH, "--llm-config", settings_file(tmp_path, healthy), "--out", str(folder)
        )
    assert again.returncode == 0, again.stderr
    data = json.loads(again.stdout)
    assert data["episodes_run"] == 1  # the fallen-back episode was not taken as done
    assert data["episodes_fell_back"] == 0
    assert set(data["people"]["calibrated"]["methods"]) == {"llm"}


def test_the_tables_never_put_a_fallen_back_episode_under_the_method():
    base = {"task": "t", "mood": "positive", "p_help": 1.0, "engine": "llm"}
    summary = {"success": True, "steps_completed": 1, "steps_total": 1, "human_effort_s": 1.0}
    records = [
        {**base, "key": "a", "method": "micobot", "summary": summary},
        {
            **base,
            "key": "b",
            "method": "micobot",
            "summary": {**summary, "llm_fallbacks": {"meta": 2}},
        },
    ]
    rows = summarise(records)["t"]
    assert rows["micobot@llm"]["episodes"] == 1
    assert rows["micobot@llm (fell back)"]["episodes"] == 1


def test_chat_on_a_dead_server_stops_before_the_person_types(tmp_path: Path):
    url = closed_port()
    out = micobot(
        "chat", "--engine", "llm", "--llm-base-url", url, "--log", str(tmp_path / "c.jsonl")
    )
    assert out.returncode == 2
    assert url in out.stderr
