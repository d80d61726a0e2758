"""The browser demo on the LLM engine: the model understands the visitor and words the
robot's lines; the meta-planner stays offline."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("fastapi", reason="the web extra is not installed: pip install -e '.[web]'")

from micobot.engines import Engine, EngineChoice
from micobot.taskfile import load_task
from micobot.web import SessionSettings
from tests.llm.conftest import fast
from tests.llm.server import Faithful, serve
from tests.web.test_api import play_yes_to_the_end, start


def test_a_whole_episode_with_the_model_understanding_and_speaking(make_client, tmp_path: Path):
    with serve(Faithful(load_task("pour_package"))) as server:
        client = make_client(
            engines=EngineChoice(nlu=Engine.LLM, nlg=Engine.LLM, p_help=Engine.LLM),
            llm=fast(server.base_url),
        )
        state = play_yes_to_the_end(client, start(client))
    assert state["summary"]["success"]
    assert set(server.prompts()) == {"understand", "speak", "helpfulness"}  # no metaplanner
    robot = [
        e["text"] for e in state["transcript"] if e["speaker"] == "robot" and e["kind"] == "say"
    ]
    assert robot
    assert all(
        line.startswith(("Could you", "I cannot", "How about", "Sure", "Thank")) for line in robot
    )
    records = [json.loads(line) for line in (tmp_path / "logs" / state["log"]).open()]
    assert records[-1]["summary"]["llm_calls"] == len(server.requests)


def test_the_meta_planner_cannot_be_put_on_the_model():
    with pytest.raises(ValueError, match="meta-planner offline"):
        SessionSettings(engines=EngineChoice.of("llm"))
