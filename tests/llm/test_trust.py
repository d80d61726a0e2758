"""The LLM's answers and the cache of them are untrusted: a valid program that the host
cannot use is a counted fault, and its cached copy is evicted, not replayed."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from micobot.llm.client import MAX_ANSWER, ResponseCache
from micobot.llm.prompts import prompt_id, read_input
from micobot.task import Task
from tests.llm.conftest import closed_port
from tests.llm.server import Faithful, serve
from tests.llm.test_episodes import episode
from tests.program.test_host_boundary import HUGE_INT


def _cached_texts(folder: Path) -> list[str]:
    return [json.loads(p.read_text())["text"] for p in folder.rglob("*.json")]


def test_a_program_that_crashes_the_host_is_a_fault_and_is_evicted_from_the_cache(
    task: Task, tmp_path: Path
):
    faithful = Faithful(task)
    hostile = f"```python\n# allocation\n{HUGE_INT}```"

    def script(body):
        if prompt_id(body["messages"]) == "metaplanner":
            return hostile
        return faithful(body)

    cache = tmp_path / "cache"
    with serve(script) as server:
        s = episode(task, server.base_url, p_help=1.0, cache=cache).summary
    assert s["steps_completed"] >= 1
    assert s["faults"] >= 1
    assert s["llm_fallbacks"].get("meta", 0) >= 1
    assert all(hostile not in text for text in _cached_texts(cache))
    # a rerun against a healthy server asks it again, and gets a good program
    with serve(faithful) as healthy:
        again = episode(task, healthy.base_url, p_help=1.0, cache=cache).summary
    assert "metaplanner" in healthy.prompts()
    assert again["faults"] == 0


def test_a_hand_edited_cache_entry_is_a_fault_and_is_evicted_even_with_no_server(
    task: Task, tmp_path: Path
):
    cache = tmp_path / "cache"
    with serve(Faithful(task)) as server:
        episode(task, server.base_url, p_help=1.0, cache=cache)
    edited = 0
    for path in cache.rglob("*.json"):
        record = json.loads(path.read_text())
        if "# allocation" in record["text"]:
            record["text"] = f"```python\n# allocation\n{HUGE_INT}```"
            path.write_text(json.dumps(record))
            edited += 1
    assert edited
    s = episode(task, closed_port(), p_help=1.0, cache=cache).summary
    assert s["termination"]
    assert s["faults"] >= 1
    assert all(HUGE_INT not in text for text in _cached_texts(cache))


def test_a_malformed_cache_entry_is_evicted(tmp_path: Path):
    cache = ResponseCache(tmp_path)
    key = ResponseCache.key({"model": "m"})
    cache.put(key, {"model": "m"}, "fine", 3)
    assert cache.get(key) is not None
    path = next(tmp_path.rglob("*.json"))
    for bad in ('{"text": 5}', "[1, 2]", "{", json.dumps({"text": "x" * (MAX_ANSWER + 1)})):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(bad)
        assert cache.get(key) is None
        assert not path.exists()


def test_the_meta_planner_is_given_next_step_and_the_symbolic_state(task: Task):
    faithful = Faithful(task)
    seen: list[dict[str, Any]] = []

    def script(body):
        if prompt_id(body["messages"]) == "metaplanner":
            seen.append(read_input(body["messages"][-1]["content"]))
        return faithful(body)

    with serve(script) as server:
        s = episode(task, server.base_url, p_help=1.0).summary
    assert s["faults"] == 0
    assert seen  # the person spoke, so the model was asked
    for data in seen:
        assert 1 <= data["next_step"] <= len(task.steps)
        state = data["state"]
        assert set(state["objects"]) == {o.name for o in task.objects}
        assert {"robot_at", "human_at", "true"} <= set(state)
    # the state moves with the episode: the objects are not where they started every time
    assert len({json.dumps(d["state"], sort_keys=True) for d in seen}) > 1
    assert len({d["next_step"] for d in seen}) > 1
