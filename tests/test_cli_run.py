"""``micobot run``: one simulated episode from the command line, as a user runs it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from PIL import Image

from tests.clirun import micobot


def run_json(*args: str, cwd: Path | None = None) -> dict[str, Any]:
    out = micobot("run", "--json", *args, cwd=cwd)
    assert out.returncode == 0, out.stderr
    assert "Traceback" not in out.stderr
    lines = out.stdout.strip().splitlines()
    assert len(lines) == 1, out.stdout  # one JSON object and nothing else
    data = json.loads(lines[0])
    assert isinstance(data, dict)
    return data


def test_run_json_has_the_summary_and_the_dialog():
    data = run_json("--seed", "1")
    for key in (
        "success",
        "steps_completed",
        "steps_total",
        "human_steps",
        "human_effort_s",
        "termination",
        "turns",
        "dialog",
    ):
        assert key in data, key
    assert isinstance(data["success"], bool)
    assert data["steps_total"] == 5  # pour_package by default
    assert isinstance(data["steps_completed"], int)
    assert isinstance(data["human_steps"], int)
    assert 0 <= data["human_steps"] <= data["steps_completed"] <= data["steps_total"]
    assert isinstance(data["human_effort_s"], float | int)
    assert data["termination"] in (
        "success",
        "irrecoverable_failure",
        "infeasible_twice",
        "human_refused_twice",
        "max_steps",
    )
    assert data["success"] is (data["termination"] == "success")
    assert isinstance(data["turns"], int)
    assert data["turns"] >= 1
    assert data["seed"] == 1
    dialog = data["dialog"]
    assert isinstance(dialog, list)
    assert dialog
    for line in dialog:
        assert set(line) == {"speaker", "act", "text"}
        assert line["speaker"] in ("robot", "human")
        assert isinstance(line["act"], str)
        assert line["act"]
        assert isinstance(line["text"], str)
        assert line["text"].strip()
    assert dialog[0]["speaker"] == "human"  # the opening line
    assert any(line["speaker"] == "robot" for line in dialog)


def test_run_json_is_deterministic_and_depends_on_the_seed():
    assert run_json("--seed", "3") == run_json("--seed", "3")
    runs = [json.dumps(run_json("--seed", str(s), "--person-p-help", "0.5")) for s in (4, 5, 6)]
    assert len(set(runs)) > 1


def test_run_honours_the_task_and_the_human():
    data = run_json("--task", "assemble_car", "--person-p-help", "1", "--human-initiative", "0")
    assert data["task"] == "assemble_car"
    assert data["steps_total"] == 8
    assert data["human_steps"] >= 4  # steps 4, 6, 7 and 8 only the human can do
    assert data["human_effort_s"] > 0
    assert data["initial_acceptance"] == 1.0


def test_render_gif_has_several_frames(tmp_path):
    target = tmp_path / "out.gif"
    data = run_json("--seed", "1", "--render", str(target))
    assert target.is_file()
    with Image.open(target) as gif:
        assert gif.format == "GIF"
        frames = getattr(gif, "n_frames", 1)
        assert frames > 1
        assert frames <= data["turns"] + 1
        assert min(gif.size) > 0


def test_render_folder_writes_one_png_per_turn(tmp_path):
    folder = tmp_path / "frames"
    data = run_json("--seed", "2", "--render", str(folder))
    frames = sorted(folder.glob("*.png"))
    assert len(frames) == data["turns"] + 1
    sizes = set()
    for f in frames:
        with Image.open(f) as image:
            assert image.format == "PNG"
            assert image.mode == "RGB"
            sizes.add(image.size)
    assert len(sizes) == 1
    first, last = (np_bytes(frames[0]), np_bytes(frames[-1]))
    assert first != last  # the last picture shows the work done


def np_bytes(path: Path) -> bytes:
    with Image.open(path) as image:
        return image.tobytes()


def test_log_writes_and_appends_jsonl(tmp_path):
    log = tmp_path / "episode.jsonl"
    data = run_json("--seed", "1", "--log", str(log))
    records = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    assert records[0]["turn"] == 0
    assert records[0]["seed"] == 1
    summary = records[-1]["summary"]
    assert summary == {k: v for k, v in data.items() if k != "dialog"}
    assert len(records) == data["turns"] + 2
    run_json("--seed", "1", "--log", str(log))
    again = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    assert len(again) == 2 * len(records)
    assert again[len(records) :] == records


def test_run_prints_the_dialog_and_the_outcome():
    out = micobot("run", "--seed", "1")
    assert out.returncode == 0, out.stderr
    data = run_json("--seed", "1")
    assert "steps" in out.stdout
    for line in data["dialog"]:
        assert line["text"] in out.stdout
    assert f"{data['steps_completed']}/{data['steps_total']} steps" in out.stdout


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--person-p-help", "2"], ["--person-p-help", "[0, 1]"]),
        (["--p-help", "-0.5"], ["--person-p-help", "[0, 1]", "deprecated"]),
        (["--human-silence", "1.5"], ["--human-silence", "[0, 1]"]),
        (["--mood", "grumpy"], ["grumpy", "--mood", "positive, negative"]),
        (["--task", "no_such_task"], ["unknown task", "pour_package"]),
    ],
)
def test_bad_options_exit_2_with_a_message_and_no_traceback(args, words):
    out = micobot("run", *args)
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert "Traceback" not in out.stdout + out.stderr
    message = " ".join((out.stdout + out.stderr).lower().split())
    for word in words:
        assert word.lower() in message, (word, message)


@pytest.mark.parametrize("where", ["missing_folder", "a_folder"])
def test_an_unwritable_log_path_gives_a_message_not_a_traceback(tmp_path, where):
    target = tmp_path / "missing" / "episode.jsonl" if where == "missing_folder" else tmp_path
    out = micobot("run", "--seed", "1", "--log", str(target))
    assert "Traceback" not in out.stderr, out.stderr[-600:]
    assert out.returncode == 2  # nothing is created silently: the folder must exist
    message = " ".join(out.stderr.split())
    if where == "missing_folder":
        assert f"--log: no folder {target.parent}" in message
        assert not target.parent.exists()
    else:
        assert str(target) in message


def test_rendering_onto_an_existing_file_gives_a_message_not_a_traceback(tmp_path):
    target = tmp_path / "frames"
    target.write_text("not a folder", encoding="utf-8")
    out = micobot("run", "--seed", "1", "--render", str(target))
    assert "Traceback" not in out.stderr, out.stderr[-600:]
    assert out.returncode == 2
    assert str(target) in " ".join(out.stderr.split())


def test_an_absurd_alpha_is_a_clear_error_not_a_traceback():
    out = micobot("run", "--alpha", "1e308")
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    assert "must be in (0, 1000]" in out.stderr
