"""The remote executor against drivers that misbehave: cancels, deadlines, silence, bad
reports and other versions."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np
import pytest
from websockets.sync.server import ServerConnection, serve

from micobot import protocol
from micobot.errors import RobotLinkError
from micobot.executors import Status
from micobot.remote import LinkSettings, RemoteRobot
from micobot.taskfile import load_task
from tests.robot.driver import sim_driver

TASK = load_task("pour_package")
FAST = LinkSettings(heartbeat_s=0.1, lost_after_s=0.5, cancel_grace_s=0.5)


@contextmanager
def fake_driver(script: Callable[[ServerConnection], None]) -> Iterator[str]:
    """A driver in this process that says hello, then runs ``script``."""

    def handler(ws: ServerConnection) -> None:
        ws.recv()
        ws.send(protocol.dump(protocol.Hello(role="driver", name="fake")))
        script(ws)

    with serve(handler, "127.0.0.1", 0) as server:
        thread = threading.Thread(target=server.serve_forever, daemon=True)
        thread.start()
        yield f"ws://127.0.0.1:{server.socket.getsockname()[1]}"
        server.shutdown()
    thread.join(timeout=2)


def test_the_operator_cancels_an_action_in_flight():
    with sim_driver("--hang-step", "1", "--hang-s", "30") as driver:
        with RemoteRobot(driver.url, TASK, LinkSettings(deadline_s=20)) as robot:
            robot.reset(np.random.default_rng(0))
            threading.Timer(0.3, robot.cancel, ("the operator pressed stop",)).start()
            started = time.monotonic()
            outcome = robot.execute(TASK.steps[0], 5.0)
            took = time.monotonic() - started
        driver.wait_for("outcome 1: cancelled")
    assert outcome.status is Status.CANCELLED
    assert outcome.note == "the operator pressed stop"
    assert 0.3 <= took < 5.0
    assert robot.timeouts == 0


def test_past_the_deadline_it_is_cancelled_and_the_next_call_is_not_confused_by_a_late_answer():
    with (
        sim_driver("--hang-step", "1", "--hang-s", "1.5") as driver,
        RemoteRobot(driver.url, TASK, LinkSettings(deadline_s=0.3)) as robot,
    ):
        first = robot.execute(TASK.steps[0], 5.0)
        second = robot.execute(TASK.steps[0], 5.0)  # the hang is on the first attempt only
    assert first.status is Status.TIMEOUT
    assert first.note.startswith("timed out after 0.3 s")
    assert robot.timeouts == 1
    assert second.status in (Status.SUCCESS, Status.FAILURE)
    assert second.seconds > 0.3  # the driver's own seconds, not the wall clock's


def test_a_driver_that_goes_silent_is_lost_after_its_heartbeats_stop():
    with (
        fake_driver(lambda ws: time.sleep(3)) as url,
        RemoteRobot(url, TASK, FAST) as robot,
    ):
        outcome = robot.execute(TASK.steps[0], 5.0)
    assert outcome.status is Status.LOST
    assert "no message for 0.5 s" in outcome.note
    assert robot.execute(TASK.steps[0], 5.0).status is Status.LOST  # and stays lost


def test_a_report_in_names_the_task_does_not_know_is_dropped_and_recorded():
    def script(ws: ServerConnection) -> None:
        report = protocol.World(
            robot="garage",
            human="couch",
            objects={"bowl": "couch", "unicorn": "couch", "package": "moon"},
            done_by_human=(2, 9),
        )
        ws.send(protocol.dump(report))
        ws.send('{"type": "outcome", "id": "1"}')  # malformed
        time.sleep(1)

    taps: list[tuple[str, str]] = []
    with (
        fake_driver(script) as url,
        RemoteRobot(url, TASK, FAST, tap=lambda d, t: taps.append((d, t))) as robot,
    ):
        time.sleep(0.4)
        seen = robot.perceive()
        assert robot.perceive() is None  # taken once
    assert seen is not None
    assert seen.robot is None
    assert seen.human == "couch"
    assert dict(seen.locations) == {"bowl": "couch"}
    assert seen.done_by_human == (1,)  # 0-based
    faults = [t for d, t in taps if d == "fault"]
    assert any("'garage' is not a site" in f for f in faults)
    assert any("unicorn" in f for f in faults)
    assert any("moon" in f for f in faults)
    assert any("no step 9" in f for f in faults)
    assert any("outcome.status: Field required" in f for f in faults)
    assert (
        "sent",
        protocol.dump(
            protocol.Hello(role="brain", name="micobot", task="pour_package", heartbeat_s=0.1)
        ),
    ) in taps


def test_a_driver_of_another_version_is_refused_at_hello():
    def handler(ws: ServerConnection) -> None:
        ws.recv()
        ws.send('{"v": 2, "type": "hello", "role": "driver", "name": "future"}')
        time.sleep(0.5)

    with serve(handler, "127.0.0.1", 0) as server:
        threading.Thread(target=server.serve_forever, daemon=True).start()
        url = f"ws://127.0.0.1:{server.socket.getsockname()[1]}"
        with pytest.raises(RobotLinkError, match="protocol version 2, this micobot speaks 1"):
            RemoteRobot(url, TASK, FAST).connect()
        server.shutdown()


def test_a_driver_for_another_task_closes_the_door():
    with sim_driver("--task", "serve_dinner") as driver:
        with pytest.raises(RobotLinkError, match="did not say hello"):
            RemoteRobot(driver.url, TASK, FAST).connect()
        driver.wait_for("refused a brain for task pour_package")


def test_heard_lines_and_said_lines_cross_the_link():
    said: list[str] = []

    def script(ws: ServerConnection) -> None:
        ws.send(protocol.dump(protocol.Heard(text="I'll do the scissors")))
        for _ in range(20):
            message = protocol.parse(ws.recv())
            if isinstance(message, protocol.Say):
                said.append(message.text)
                return

    with fake_driver(script) as url, RemoteRobot(url, TASK, FAST) as robot:
        robot.say("Could you open the package?", "ask_for_help")
        time.sleep(0.3)
        heard = robot.heard()
    assert heard == ["I'll do the scissors"]
    assert said == ["Could you open the package?"]


def test_settings_that_cannot_work_are_refused():
    with pytest.raises(ValueError, match="lost_after_s must be longer"):
        LinkSettings(heartbeat_s=2.0, lost_after_s=1.0)
    with pytest.raises(RobotLinkError, match="not a WebSocket address"):
        RemoteRobot("http://localhost:1", TASK)


def test_each_episode_gets_its_own_connection_and_a_lost_one_is_replaced():
    with sim_driver("--drop-after", "2") as driver:
        robot = RemoteRobot(driver.url, TASK, FAST)
        try:
            robot.reset(np.random.default_rng(0))
            assert robot.execute(TASK.steps[0], 5.0).status in (Status.SUCCESS, Status.FAILURE)
            assert robot.execute(TASK.steps[1], 5.0).status is Status.LOST  # dropped
            robot.reset(np.random.default_rng(1))
            assert robot.lost is None
            again = robot.execute(TASK.steps[0], 5.0)  # a fresh apartment: step 1 is not done
        finally:
            robot.close()
        driver.wait_for("episode 2: brain connected")
    assert again.status in (Status.SUCCESS, Status.FAILURE)
    assert "already done" not in again.note
