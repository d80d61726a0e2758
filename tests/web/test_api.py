"""The browser demo's HTTP API, through FastAPI's TestClient: episodes, input, isolation, limits."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from micobot.interaction import Termination

pytest.importorskip("fastapi", reason="the web extra is not installed: pip install -e '.[web]'")


def play_yes_to_the_end(client, state: dict[str, Any], limit: int = 30) -> dict[str, Any]:
    for _ in range(limit):
        if state["finished"]:
            return state
        assert state["phase"] == "your_turn", state
        response = client.post(f"/api/sessions/{state['session']}/say", json={"text": "yes"})
        assert response.status_code == 200, response.text
        state = response.json()
    raise AssertionError("the episode did not end")


def start(client, task: str = "pour_package", seed: int = 0) -> dict[str, Any]:
    response = client.post("/api/sessions", json={"task": task, "seed": seed})
    assert response.status_code == 201, response.text
    state: dict[str, Any] = response.json()
    return state


def test_the_page_and_its_files_are_served_without_outside_resources(client):
    page = client.get("/")
    assert page.status_code == 200
    assert "/static/app.js" in page.text
    assert "http://" not in page.text
    assert "https://" not in page.text
    assert "default-src 'self'" in page.headers["content-security-policy"]
    for name in ("app.js", "style.css"):
        static = client.get(f"/static/{name}")
        assert static.status_code == 200
        assert "http://" not in static.text
        assert "https://" not in static.text


def test_tasks_are_the_builtin_ones(client):
    from micobot.taskfile import builtin_tasks

    listing = client.get("/api/tasks").json()
    assert [t["name"] for t in listing] == list(builtin_tasks())
    pour = next(t for t in listing if t["name"] == "pour_package")
    assert pour["steps"] == 5


def test_a_whole_episode_over_http_to_success(client, tmp_path: Path):
    state = start(client)
    assert state["phase"] == "your_turn"
    first_frame = state["frame_version"]
    assert client.get(state["frame"]).content[:8] == b"\x89PNG\r\n\x1a\n"
    state = play_yes_to_the_end(client, state)
    assert state["summary"]["success"]
    # Asked, with its reason, for the one step it cannot do: cutting the package open.
    assert state["summary"]["human_steps"] == 1
    by = {row["number"]: row["by"] for row in state["plan"]}
    assert by == {1: "robot", 2: "robot", 3: "robot", 4: "you", 5: "robot"}
    assert all(row["state"] == "done" for row in state["plan"])
    assert state["frame_version"] > first_frame
    said = [(e["speaker"], e["text"]) for e in state["transcript"] if e["kind"] == "say"]
    assert ("human", "yes") in said
    assert any(who == "robot" for who, _ in said)
    assert [p["turn"] for p in state["p_help"]] == list(range(1, state["turn"] + 1))
    assert state["p_help"][-1]["p_help"] > state["p_help"][0]["p_help"]  # "yes" raised p_H
    records = [json.loads(line) for line in (tmp_path / "logs" / state["log"]).open()]
    assert records[-1]["summary"]["success"]
    again = client.post(f"/api/sessions/{state['session']}/say", json={"text": "yes"})
    assert again.status_code == 409
    assert "finished" in again.json()["detail"]


def test_a_refusal_keeps_the_steps_with_the_robot_or_asks_again(client):
    state = start(client)
    while state["phase"] == "your_turn" and not any(
        e["speaker"] == "robot" and e["kind"] == "say" for e in state["transcript"]
    ):
        state = client.post(f"/api/sessions/{state['session']}/say", json={"text": ""}).json()
    planned_for_you = [r["number"] for r in state["plan"] if r["agent"] == "H"]
    assert planned_for_you  # the robot asked because it planned steps for the person
    state = client.post(
        f"/api/sessions/{state['session']}/say", json={"text": "No, I am busy, do it yourself."}
    ).json()
    assert state["p_help"][-1]["p_help"] < state["p_help"][-2]["p_help"]


@pytest.mark.parametrize(
    ("path", "body", "status", "message"),
    [
        ("/api/sessions", {"task": "no_such_task"}, 422, "unknown task 'no_such_task'"),
        ("/api/sessions", {"task": "/etc/passwd"}, 422, "choose one of"),
        ("/api/sessions", {"task": "pour_package", "seed": -1}, 422, "greater than or equal"),
        ("/api/sessions", {"task": 7}, 422, "valid string"),
        ("/api/sessions", {"task": "pour_package", "code": "x"}, 422, "Extra inputs"),
    ],
)
def test_invalid_new_sessions_get_a_4xx_with_a_message(client, path, body, status, message):
    response = client.post(path, json=body)
    assert response.status_code == status
    assert message in json.dumps(response.json())


def test_invalid_lines_get_a_4xx_with_a_message(client):
    sid = start(client)["session"]
    long = client.post(f"/api/sessions/{sid}/say", json={"text": "x" * 501})
    assert long.status_code == 422
    assert "at most 500 characters" in long.text
    wrong = client.post(f"/api/sessions/{sid}/say", json={"text": ["yes"]})
    assert wrong.status_code == 422
    assert "valid string" in wrong.text
    not_json = client.post(
        f"/api/sessions/{sid}/say", content=b"yes", headers={"content-type": "application/json"}
    )
    assert not_json.status_code == 422
    confirm = client.post(f"/api/sessions/{sid}/confirm", json={"allow": True})
    assert confirm.status_code == 409
    assert "not waiting for a confirm" in confirm.json()["detail"]
    state = client.get(f"/api/sessions/{sid}").json()  # none of it reached the episode
    assert not [e for e in state["transcript"] if e["speaker"] == "human"]


@pytest.mark.parametrize("sid", ["nope", "a" * 40, "../etc"])
def test_unknown_sessions_are_404_with_a_message(client, sid):
    for response in (
        client.get(f"/api/sessions/{sid}"),
        client.post(f"/api/sessions/{sid}/say", json={"text": "yes"}),
        client.get(f"/api/sessions/{sid}/frame.png"),
        client.delete(f"/api/sessions/{sid}"),
    ):
        assert response.status_code in (404, 422), response.text
        assert response.json()["detail"]


def test_two_sessions_do_not_see_each_other(client):
    a, b = start(client), start(client, seed=1)
    assert a["session"] != b["session"]
    assert len(a["session"]) >= 32
    client.post(f"/api/sessions/{a['session']}/say", json={"text": "hello robot, I am Alice"})
    seen_by_b = client.get(f"/api/sessions/{b['session']}").json()
    assert not [e for e in seen_by_b["transcript"] if e["speaker"] == "human"]
    assert seen_by_b["turn"] == b["turn"]
    seen_by_a = client.get(f"/api/sessions/{a['session']}").json()
    assert [e["text"] for e in seen_by_a["transcript"] if e["speaker"] == "human"] == [
        "hello robot, I am Alice"
    ]
    assert seen_by_a["log"] != seen_by_b["log"]


def test_expiry_ends_the_session_and_its_thread(make_client, clock, tmp_path: Path):
    client = make_client(ttl_s=60.0)
    state = start(client)
    store = client.app.state.sessions
    session = store.get(state["session"])
    assert session.alive
    clock.now += 30
    assert client.get(f"/api/sessions/{state['session']}").status_code == 200  # used: kept
    clock.now += 61
    response = client.get(f"/api/sessions/{state['session']}")
    assert response.status_code == 404
    assert "expired" in response.json()["detail"]
    assert not session.alive
    assert session.snapshot()["ended"] == "expired"
    records = [json.loads(line) for line in (tmp_path / "logs" / state["log"]).open()]
    assert records[-1] == {"ended": "expired"}
    assert len(store) == 0


def test_the_session_cap_refuses_with_503_until_one_ends(make_client):
    client = make_client(max_sessions=2)
    first, _ = start(client), start(client)
    full = client.post("/api/sessions", json={"task": "pour_package"})
    assert full.status_code == 503
    assert "full" in full.json()["detail"]
    assert full.headers["retry-after"]
    assert client.delete(f"/api/sessions/{first['session']}").status_code == 204
    assert client.get(f"/api/sessions/{first['session']}").status_code == 404
    start(client)


def test_confirm_physical_waits_for_the_person_and_can_block(make_client):
    client = make_client(confirm_physical=True)
    state = start(client)
    assert state["phase"] == "confirm"
    assert state["pending"] == {
        "step": 1,
        "primitive": "pickplace(bowl, coffee_table)",
        "words": "bring the bowl to the coffee table",
    }
    say = client.post(f"/api/sessions/{state['session']}/say", json={"text": "yes"})
    assert say.status_code == 409
    state = client.post(f"/api/sessions/{state['session']}/confirm", json={"allow": False}).json()
    assert [e["kind"] for e in state["transcript"] if e["speaker"] == "robot"] == ["blocked"]
    assert state["plan"][0]["state"] != "done"
    for _ in range(10):
        if state["phase"] == "confirm":
            state = client.post(
                f"/api/sessions/{state['session']}/confirm", json={"allow": True}
            ).json()
        elif state["phase"] == "your_turn":
            state = client.post(f"/api/sessions/{state['session']}/say", json={"text": ""}).json()
        if state["plan"][0]["state"] == "done":
            break
    assert state["plan"][0]["by"] == "robot"


def test_slash_state_points_at_the_plan_pane_and_does_not_repeat_the_plan(client):
    state = start(client)
    state = client.post(f"/api/sessions/{state['session']}/say", json={"text": "/state"}).json()
    notes = [e["text"] for e in state["transcript"] if e["speaker"] == "system"]
    assert notes
    assert "plan is on the right" in notes[-1]
    assert "p_H) is 0." in notes[-1]
    for row in state["plan"]:  # the pane has every step; the note has none of them
        assert row["primitive"] not in notes[-1]
        assert row["words"] not in notes[-1]
    assert state["phase"] == "your_turn"


def test_the_plan_and_the_events_carry_plain_words_beside_the_code(client):
    state = start(client)
    first = state["plan"][0]
    assert first["primitive"] == "pickplace(bowl, coffee_table)"
    assert first["words"] == "bring the bowl to the coffee table"
    done = [e for e in state["transcript"] if e.get("step") is not None]
    assert done, state["transcript"]
    assert all("_" not in e["words"] for e in done)


def test_an_unknown_slash_word_is_answered_and_costs_no_turn(client):
    state = start(client)
    turn = state["turn"]
    state = client.post(f"/api/sessions/{state['session']}/say", json={"text": "/plan"}).json()
    notes = [e["text"] for e in state["transcript"] if e["speaker"] == "system"]
    assert "/plan" in notes[-1]
    assert "/help" in notes[-1]
    assert state["turn"] == turn
    assert not [e for e in state["transcript"] if e["speaker"] == "human"]


def test_the_ending_is_said_in_words(client):
    state = start(client)
    sid = state["session"]
    for _ in range(20):
        if state["finished"]:
            break
        state = client.post(f"/api/sessions/{sid}/say", json={"text": "no, never"}).json()
    assert state["finished"]
    assert state["ending"] in {t.words for t in Termination}
    assert "_" not in state["ending"]


def test_the_legend_names_every_object_with_where_it_rests(client):
    state = start(client)
    legend = {m["name"]: m for m in state["legend"]}
    assert set(legend) == {"bowl", "package", "scissors"}
    assert legend["package"]["where"] == "on the kitchen counter"
    assert legend["package"]["states"] == []
    assert len({m["letter"] for m in state["legend"]}) == 3


def test_a_robot_model_that_cannot_load_is_a_400_not_a_crash(make_client, tmp_path: Path):
    client = make_client(qr=str(tmp_path / "no-model-here"))
    response = client.post("/api/sessions", json={"task": "pour_package"})
    assert response.status_code == 400
    assert "no-model-here" in response.json()["detail"]
    assert len(client.app.state.sessions) == 0


def test_each_session_is_recorded_as_mcap_when_asked(make_client, tmp_path: Path):
    from micobot.recording import read_messages

    client = make_client(mcap_dir=tmp_path / "mcap")
    state = play_yes_to_the_end(client, start(client))
    assert state["summary"]["success"]
    [recording] = list((tmp_path / "mcap").glob("*.mcap"))
    assert recording.stem == Path(state["log"]).stem
    messages = read_messages(recording)
    turns = [m for topic, _, m in messages if topic == "/turn"]
    assert [t["turn"] for t in turns] == list(range(1, state["turn"] + 1))
    said = [e["text"] for e in state["transcript"] if e["kind"] == "say"]
    assert [m["message"] for topic, _, m in messages if topic == "/dialog"] == said
