"""The command line on the LLM engine, against the scripted server, as a user runs it."""

from __future__ import annotations

import json
from pathlib import Path

from micobot.task import Task
from tests.clirun import micobot
from tests.llm.server import Server


def settings_file(tmp_path: Path, server: Server) -> str:
    path = tmp_path / "llm.yaml"
    path.write_text(
        f"base_url: {server.base_url}\nmodel: test-model\ntimeout_s: 5\nmax_retries: 0\n"
    )
    return str(path)


def test_run_on_the_llm_engine_reports_its_usage(tmp_path: Path, faithful: Server):
    out = micobot(
        "run",
        "--engine",
        "llm",
        "--seed",
        "2",
        "--person-p-help",
        "1",
        "--llm-config",
        settings_file(tmp_path, faithful),
        "--json",
    )
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["llm_calls"] == len(faithful.requests) > 0
    assert summary["llm_tokens"] > 0
    assert summary["llm_fallbacks"] == {}
    assert summary["dialog"]


def test_a_mixed_setup_uses_the_model_only_where_asked(tmp_path: Path, faithful: Server):
    out = micobot(
        "run",
        "--nlu",
        "llm",
        "--seed",
        "2",
        "--llm-config",
        settings_file(tmp_path, faithful),
        "--json",
    )
    assert out.returncode == 0, out.stderr
    assert set(faithful.prompts()) == {"understand"}


def test_run_the_pure_llm_baseline(tmp_path: Path, faithful: Server):
    out = micobot(
        "run",
        "--method",
        "llm",
        "--seed",
        "2",
        "--person-p-help",
        "1",
        "--llm-config",
        settings_file(tmp_path, faithful),
        "--json",
    )
    assert out.returncode == 0, out.stderr
    assert "allocate" in faithful.prompts()
    assert json.loads(out.stdout)["steps_completed"] >= 1


def test_parse_with_the_model(tmp_path: Path, faithful: Server):
    out = micobot(
        "parse",
        "-u",
        "Sure, I'll cut it open.",
        "--pending-step",
        "4",
        "--next-step",
        "4",
        "--engine",
        "llm",
        "--llm-config",
        settings_file(tmp_path, faithful),
        "--json",
    )
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["act"] == "accept"
    assert data["human_steps"] == [4]
    assert data["llm_calls"] == 1


def test_a_dead_server_still_gives_an_episode_when_fall_backs_are_allowed(tmp_path: Path):
    from tests.llm.conftest import closed_port

    out = micobot(
        "run",
        "--engine",
        "llm",
        "--llm-base-url",
        closed_port(),
        "--llm-timeout",
        "1",
        "--allow-fallback",
        "--json",
    )
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["llm_calls"] == 0
    assert summary["llm_failures"] >= 1
    assert summary["llm_fallbacks"]


def test_a_bad_llm_config_is_a_clear_error(tmp_path: Path):
    bad = tmp_path / "llm.yaml"
    bad.write_text("timeout: 5\n")
    out = micobot("run", "--engine", "llm", "--llm-config", str(bad))
    assert out.returncode == 2
    assert str(bad) in out.stderr
    assert "unknown setting 'timeout'" in out.stderr
    out = micobot("run", "--engine", "gpt")
    assert out.returncode == 2
    assert "--engine: 'gpt' is not one of offline, llm" in out.stderr


def test_b1_is_the_llm_allocator_with_oracle_skills_and_a_helpful_person(
    tmp_path: Path, faithful: Server
):
    out = micobot(
        "bench",
        "--task",
        "pour_package",
        "--methods",
        "b1",
        "--trials",
        "2",
        "--moods",
        "negative",
        "--person-p-help",
        "0",
        "--llm-config",
        settings_file(tmp_path, faithful),
        "--out",
        str(tmp_path / "b"),
        "--json",
    )
    assert out.returncode == 0, out.stderr
    b1 = json.loads(out.stdout)["people"]["calibrated"]["methods"]["b1"]
    # the person always agrees and the robot's skills never fail: every episode succeeds
    assert b1["success_rate"] == 1.0
    assert "allocate" in faithful.prompts()


def test_bench_with_the_llm_method_caches_and_resumes(tmp_path: Path, faithful: Server, task: Task):
    args = [
        "bench",
        "--task",
        "pour_package",
        "--methods",
        "micobot,llm",
        "--trials",
        "1",
        "--moods",
        "positive",
        "--person-p-help",
        "1",
        "--engine",
        "llm",
        "--llm-config",
        settings_file(tmp_path, faithful),
        "--out",
        str(tmp_path / "b"),
        "--json",
    ]
    first = micobot(*args)
    assert first.returncode == 0, first.stderr
    data = json.loads(first.stdout)
    assert data["episodes_run"] == 2
    assert set(data["people"]["calibrated"]["methods"]) == {"micobot@llm", "llm@llm"}
    assert data["people"]["calibrated"]["methods"]["micobot@llm"]["llm_calls"] > 0
    assert (tmp_path / "b" / "llm-cache").is_dir()  # on by default for benchmarks
    sent = len(faithful.requests)
    (tmp_path / "b" / "episodes.jsonl").unlink()  # rerun everything: the cache answers
    again = micobot(*args)
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["episodes_run"] == 2
    assert len(faithful.requests) == sent
    records = [
        json.loads(line) for line in (tmp_path / "b" / "episodes.jsonl").read_text().splitlines()
    ]
    assert all(r["summary"]["llm_calls"] == 0 for r in records)
    resumed = micobot(*args)
    assert json.loads(resumed.stdout)["episodes_run"] == 0
