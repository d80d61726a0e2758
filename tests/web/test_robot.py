"""The browser demo with a robot behind it (``serve --robot``): each session's steps go to
the driver, the page can stop a step in flight, and a driver that is not there is a 502."""

from __future__ import annotations

import time
from typing import Any

from tests.robot.driver import sim_driver
from tests.web.test_api import play_yes_to_the_end, start


def wait_for_your_turn(client, state: dict[str, Any]) -> dict[str, Any]:
    for _ in range(200):
        if state["phase"] != "robot":
            return state
        time.sleep(0.05)
        state = client.get(f"/api/sessions/{state['session']}").json()
    raise AssertionError("the robot never handed back")


def test_a_session_plays_through_the_robot(make_client):
    with sim_driver() as driver:
        client = make_client(robot_url=driver.url)
        state = play_yes_to_the_end(client, start(client))
        printed = driver.output()
    assert state["summary"]["success"]
    robot_did = [
        e["step"] for e in state["transcript"] if e["speaker"] == "robot" and e["kind"] == "do"
    ]
    executed = [int(x.split("step ")[1].split()[0]) for x in printed if x.startswith("execute")]
    assert executed == robot_did
    said = [x.removeprefix("say: ") for x in printed if x.startswith("say: ")]
    assert said == [
        e["text"] for e in state["transcript"] if e["speaker"] == "robot" and e["kind"] == "say"
    ]


def test_the_page_stops_a_robot_step_in_flight(make_client):
    with sim_driver("--hang-step", "1", "--hang-s", "60") as driver:
        client = make_client(robot_url=driver.url, turn_timeout_s=0.5)
        state = start(client)  # returns while the robot still hangs on step 1
        assert state["phase"] == "robot"
        driver.wait_for("hanging on step 1")
        response = client.post(f"/api/sessions/{state['session']}/cancel")
        assert response.status_code == 200, response.text
        state = wait_for_your_turn(client, response.json())
        driver.wait_for("outcome 1: cancelled")
    blocked = [e for e in state["transcript"] if e["kind"] == "blocked"]
    assert "cancelled by the operator (web page)" in blocked[0]["text"]
    again = client.post(f"/api/sessions/{state['session']}/cancel")
    assert again.status_code == 409


def test_no_driver_is_a_502_naming_the_address(make_client):
    client = make_client(robot_url="ws://127.0.0.1:9")
    response = client.post("/api/sessions", json={"task": "pour_package", "seed": 0})
    assert response.status_code == 502
    assert "ws://127.0.0.1:9" in response.json()["detail"]
