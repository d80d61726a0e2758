"""`micobot study init | simulate | analyze | export` as a user runs them."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from typer.testing import CliRunner

from micobot.cli import app
from tests.clirun import micobot

runner = CliRunner()


def test_init_simulate_analyze_export(tmp_path: Path):
    d = tmp_path / "D"
    assert micobot("study", "init", str(d)).returncode == 0
    db = str(d / "s.db")
    run = micobot(
        "study", "simulate", "--design", str(d / "offline.yaml"), "--participants", "4", "--db", db
    )
    assert run.returncode == 0, run.stderr
    assert "simulated 4 participants (8 trials)" in run.stdout
    out = micobot("study", "analyze", db, "--json")
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report["participants"]["complete"] == 4
    assert set(report["conditions"]) == {"micobot", "no-hierarchy"}
    assert sum(c["trials"] for c in report["conditions"].values()) == 8
    prefs = [c["preferred_pct"] for c in report["conditions"].values()]
    assert abs(sum(prefs) - 100.0) < 1e-9
    metrics = {t["metric"]: t for t in report["tests"]}
    assert metrics["success"]["test"].startswith("Fisher")
    for item in ("satisfaction", "communication", "help_amount", "limitations"):
        assert metrics[f"likert:{item}"]["test"].startswith("Wilcoxon")
        assert metrics[f"likert:{item}"]["n"] == 4
        assert 0.0 <= metrics[f"likert:{item}"]["p_value"] <= 1.0
    table = micobot("study", "analyze", db, "--plots", str(tmp_path / "plots"))
    assert table.returncode == 0
    assert "Table III" in table.stdout
    assert (tmp_path / "plots" / "likert.png").stat().st_size > 1000
    exported = micobot("study", "export", db, "--out", str(tmp_path / "x"))
    assert exported.returncode == 0, exported.stderr
    trials = pq.read_table(tmp_path / "x" / "trials.parquet").to_pylist()
    assert len(trials) == 8
    assert {t["design"] for t in trials} == {"offline"}
    assert all(t["exported_with"] and t["design_sha256"] for t in trials)
    answers = (tmp_path / "x" / "answers.csv").read_text().splitlines()
    assert len(answers) == 1 + 4 * (4 * 2 + 1)  # header, 4 items x 2 trials + a preference each
    assert "code" not in answers[0].split(",")  # participants by number, never by their code


def test_a_second_simulation_adds_participants_and_a_bad_design_fails_clearly(tmp_path: Path):
    d = tmp_path / "D"
    assert runner.invoke(app, ["study", "init", str(d)]).exit_code == 0
    db = str(d / "s.db")
    for _ in range(2):
        run = runner.invoke(
            app,
            [
                "study",
                "simulate",
                "--design",
                str(d / "offline.yaml"),
                "--participants",
                "1",
                "--db",
                db,
            ],
        )
        assert run.exit_code == 0, run.output
    report = json.loads(runner.invoke(app, ["study", "analyze", db, "--json"]).stdout)
    assert report["participants"]["enrolled"] == 2
    other = runner.invoke(app, ["study", "simulate", "--design", str(d / "paper.yaml"), "--db", db])
    assert other.exit_code != 0
    assert "holds the data of design 'offline'" in other.stderr
    bad = d / "bad.yaml"
    bad.write_text("name: bad\ntasks: [pour_package]\nconditions: []\n")
    failed = runner.invoke(app, ["study", "simulate", "--design", str(bad), "--db", db])
    assert failed.exit_code != 0
    assert "bad.yaml:3: conditions:" in failed.stderr


def test_serve_refuses_to_start_without_a_secret(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.delenv("MICOBOT_STUDY_SECRET", raising=False)
    runner.invoke(app, ["study", "init", str(tmp_path)])
    run = runner.invoke(
        app,
        [
            "study",
            "serve",
            "--design",
            str(tmp_path / "offline.yaml"),
            "--db",
            str(tmp_path / "s.db"),
        ],
    )
    assert run.exit_code != 0
    assert "MICOBOT_STUDY_SECRET" in run.stderr
    assert not (tmp_path / "s.db").exists()  # refused before anything was made


def test_without_the_study_extra_a_study_command_says_what_to_install(monkeypatch, tmp_path):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a: None if name == "sqlalchemy" else real(name, *a),
    )
    result = runner.invoke(app, ["study", "analyze", str(tmp_path / "s.db")])
    assert result.exit_code == 1
    assert "pip install -e '.[study]'" in result.output
    assert "sqlalchemy" in result.output
    assert "Traceback" not in result.output
