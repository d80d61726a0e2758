"""Shared helpers of the study tests: a small design, a study over SQLite, a live player."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip(
    "sqlalchemy", reason="the study extra is not installed: pip install -e '.[study]'"
)
pytest.importorskip("alembic", reason="the study extra is not installed")

from micobot.study.design import LoadedDesign, parse_design
from micobot.study.service import Study
from micobot.study.store import Store
from micobot.web.sessions import SessionSettings

SMALL = """
name: small
tasks: [pour_package]
conditions:
  - {name: alpha, method: micobot}
  - {name: beta, method: no-hierarchy}
operator_gate: true
"""

LINES = ("Sure, I can do that.", "Yes, I'll do it.", "", "ok")


def small_design(text: str = SMALL) -> LoadedDesign:
    return parse_design(text, "small.yaml")


@pytest.fixture
def study(tmp_path: Path) -> Iterator[Study]:
    store = Store(tmp_path / "s.db")
    s = Study(small_design(), store, SessionSettings(log_dir=tmp_path / "logs", turn_timeout_s=20))
    yield s
    s.close()
    store.close()


def play_trial(
    study: Study, code: str, *, turns: int = 60, stop_after: int | None = None
) -> dict[str, Any]:
    """Play the participant's current trial: say the next of LINES on their turn, approve
    every gate as the experimenter; stop after ``stop_after`` lines if given."""
    said = 0
    state = study.state(code)
    for _ in range(turns):
        if state["stage"] != "trial":
            return state
        trial = state["trial"]
        if trial["waiting_for_experimenter"]:
            gate = study.overview()["gates"][0]
            study.gate(gate["trial"], True)
            state = study.state(code)
        elif trial["phase"] == "your_turn":
            if stop_after is not None and said >= stop_after:
                return state
            state = study.say(code, LINES[said % len(LINES)])
            said += 1
        else:
            state = study.state(code)
    raise AssertionError(f"the trial did not end in {turns} moves: {state}")
