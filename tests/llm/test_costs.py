"""Human costs estimated by a language model and written into the task file."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from micobot.errors import TaskFileError
from micobot.llm import LanguageModelError, LLMClient
from micobot.llm.costs import estimate_costs
from micobot.taskfile import builtin_task_text, load_task
from tests.clirun import micobot
from tests.llm.conftest import fast
from tests.llm.server import Server, last_input, serve


def incomplete(tmp_path: Path) -> Path:
    """pour_package with step 1's cost missing (block style), step 3 written in flow style
    without a cost, step 4 estimated before, and steps 2 and 5 set by hand."""
    text = builtin_task_text("pour_package")
    text = text.replace(
        "      - do: pickplace(bowl, coffee_table)\n        human_s: 3.0\n",
        "      - do: pickplace(bowl, coffee_table)   # the bowl first\n",
    )
    text = text.replace(
        "      - do: pickplace(scissors, coffee_table)\n        human_s: 3.0\n"
        "        robot: {success: 0.85, duration_s: 25.0, recoverable: true}\n",
        '      - {do: "pickplace(scissors, coffee_table)",\n'
        "         robot: {success: 0.85, duration_s: 25}}\n",
    )
    text = text.replace(
        "        human_s: 12.0\n", "        human_s: 99.0\n        human_s_estimated: true\n"
    )
    path = tmp_path / "pour.yaml"
    path.write_text(text)
    return path


def test_a_file_without_costs_names_the_command(tmp_path: Path):
    with pytest.raises(TaskFileError, match="estimate-costs") as info:
        load_task(incomplete(tmp_path))
    assert {p.field for p in info.value.problems} == {
        "plan[0].steps[0].human_s",
        "plan[1].steps[0].human_s",
    }


def test_missing_and_estimated_costs_are_written_and_hand_set_ones_kept(
    tmp_path: Path, faithful: Server
):
    path = incomplete(tmp_path)
    estimates = estimate_costs(path, LLMClient(fast(faithful.base_url)))
    # Faithful answers 4 + step number seconds for every step
    assert [(e.step, e.seconds, e.previous) for e in estimates] == [
        (1, 5, None),
        (3, 7, None),
        (4, 8, 99.0),
    ]
    task = load_task(path)
    assert [s.human_s for s in task.steps] == [5.0, 3.0, 7.0, 8.0, 5.0]
    flags = [low.human_s_estimated for a in task.plan for low in a.steps]
    assert flags == [True, False, True, True, False]
    text = path.read_text()
    assert "# the bowl first" in text
    assert "# Task 1 of the MICoBot paper" in text
    sent = last_input(faithful.requests[0])
    assert [s["step"] for s in sent["steps"]] == [1, 2, 3, 4, 5]  # the model sees the whole plan


def test_a_dry_run_writes_nothing(tmp_path: Path, faithful: Server):
    path = incomplete(tmp_path)
    before = path.read_text()
    assert len(estimate_costs(path, LLMClient(fast(faithful.base_url)), dry_run=True)) == 3
    assert path.read_text() == before


def test_a_file_with_every_cost_set_by_hand_asks_nothing(tmp_path: Path, faithful: Server):
    path = tmp_path / "pour.yaml"
    path.write_text(builtin_task_text("pour_package"))
    assert estimate_costs(path, LLMClient(fast(faithful.base_url))) == []
    assert faithful.requests == []


def test_other_problems_are_reported_not_estimated(tmp_path: Path, faithful: Server):
    path = incomplete(tmp_path)
    path.write_text(path.read_text().replace("alpha: 10.0", "alpha: -1"))
    with pytest.raises(TaskFileError, match="alpha"):
        estimate_costs(path, LLMClient(fast(faithful.base_url)))
    assert faithful.requests == []


def test_bad_estimates_are_fed_back_and_never_written(tmp_path: Path):
    path = incomplete(tmp_path)
    before = path.read_text()
    with (
        serve(lambda body: json.dumps({"seconds": [3, -1, 4]})) as server,
        pytest.raises(LanguageModelError),
    ):
        estimate_costs(path, LLMClient(fast(server.base_url)))
    assert "give one per step, 5" in server.requests[1]["messages"][-1]["content"]
    assert path.read_text() == before


def test_the_command(tmp_path: Path, faithful: Server):
    path = incomplete(tmp_path)
    out = micobot(
        "tasks",
        "estimate-costs",
        str(path),
        "--llm-base-url",
        faithful.base_url,
        "--llm-model",
        "m",
    )
    assert out.returncode == 0, out.stderr
    assert "step 4" in out.stdout
    assert "was 99 s" in out.stdout
    assert load_task(path).steps[0].human_s == 5.0
    out = micobot("tasks", "estimate-costs", str(path), "--engine", "offline")
    assert out.returncode == 2
    assert "needs a language model" in out.stderr
