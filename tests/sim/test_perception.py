"""A robot that perceives and reports: its world reports override the forward model, a
step it saw the person do is theirs, and its deadlines, cancels and losses end up in the
episode as they should."""

from __future__ import annotations

import numpy as np
import pytest

from micobot.agent import Agent
from micobot.executors import Outcome, Status, WorldReport
from micobot.interaction import EventKind, Move, RobotAction, Termination
from micobot.sim import Collaboration, layout_task
from micobot.task import Step
from micobot.taskfile import load_task
from tests.sim.test_collaboration import ScriptedHuman

POUR = load_task("pour_package")


class SeeingRobot:
    """A scripted robot with eyes: its outcomes and its reports are given in advance."""

    def __init__(self, outcomes: list[Outcome], reports: list[WorldReport | None]) -> None:
        self.outcomes, self.reports = outcomes, reports
        self.executed: list[int] = []
        self.said: list[str] = []

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def execute(self, step: Step, travel_s: float) -> Outcome:
        self.executed.append(step.index)
        return self.outcomes.pop(0)

    def perceive(self) -> WorldReport | None:
        return self.reports.pop(0) if self.reports else None

    def say(self, text: str, act: str | None = None) -> None:
        self.said.append(text)

    def heard(self) -> list[str]:
        return []


def episode(robot: SeeingRobot) -> Collaboration:
    c = Collaboration(POUR, layout_task(POUR), ScriptedHuman(), robot=robot)
    c.reset(0)
    return c


def test_a_step_seen_done_by_the_person_is_theirs_and_the_robot_moves_on():
    robot = SeeingRobot([], [WorldReport(human="coffee_table", done_by_human=(0,))])
    c = episode(robot)
    assert c.next_step == 1
    assert c.done_by[0] is Agent.HUMAN
    assert c.state.human == "coffee_table"
    assert c.state.locations["bowl"] == "coffee_table"  # the forward model filled this in
    seen = [e for e in c.events if e.kind is EventKind.DO]
    assert [(e.step, e.text) for e in seen] == [
        (0, "pickplace(bowl, coffee_table) (seen by the robot)")
    ]
    assert c.summary()["seen_by_robot"] == 1
    assert c.human_effort_s > 0


def test_a_step_seen_done_out_of_order_waits_until_it_is_next():
    robot = SeeingRobot(
        [Outcome(Status.SUCCESS, 30.0)],
        [WorldReport(done_by_human=(1,)), None, None],
    )
    c = episode(robot)
    assert c.next_step == 0  # step 2 was seen, but step 1 is not done
    c.step(RobotAction.do(0))
    assert c.done_by[:2] == [Agent.ROBOT, Agent.HUMAN]
    assert c.next_step == 2
    assert robot.executed == [0]


def test_what_the_robot_reports_overrides_the_forward_model():
    half = WorldReport(robot="couch", locations={"bowl": "couch"})
    robot = SeeingRobot([Outcome(Status.FAILURE, 120.0, changed=half, note="dropped it")], [])
    c = episode(robot)
    c.step(RobotAction.do(0))
    assert c.state.robot == "couch"
    assert c.state.locations["bowl"] == "couch"
    assert c.next_step == 0
    fail = [e for e in c.events if e.kind is EventKind.FAIL]
    assert fail[0].text == "pickplace(bowl, coffee_table) (dropped it)"


def test_a_timeout_is_a_failure_and_counted():
    robot = SeeingRobot([Outcome(Status.TIMEOUT, 2.0, note="timed out after 2 s")], [])
    c = episode(robot)
    before = c.time_s
    c.step(RobotAction.do(0))
    assert not c.finished
    assert c.summary()["robot_timeouts"] == 1
    assert c.time_s - before >= 2.0
    assert c.next_step == 0


def test_an_operator_cancel_in_flight_is_a_block_and_counted():
    robot = SeeingRobot([Outcome(Status.CANCELLED, 1.5, note="cancelled by the operator")], [])
    c = episode(robot)
    c.step(RobotAction.do(0))
    assert c.summary()["robot_cancelled"] == 1
    assert [e.kind for e in c.events][-1] is EventKind.BLOCKED
    assert c.next_step == 0


@pytest.mark.parametrize("step", [0, 1])
def test_a_lost_robot_ends_the_episode(step):
    outcomes = [Outcome(Status.SUCCESS, 30.0)] * step + [Outcome(Status.LOST, 0.0, note="gone")]
    c = episode(SeeingRobot(outcomes, []))
    for s in range(step + 1):
        c.step(RobotAction.do(s))
    assert c.termination is Termination.ROBOT_LOST
    assert c.summary()["termination"] == "robot_lost"
    assert c.summary()["steps_completed"] == step


def test_the_robots_lines_go_to_its_speaker():
    robot = SeeingRobot([], [])
    c = episode(robot)
    c.step(RobotAction.say(Move.ASK, "Could you open it?", human_steps=(3,)))
    assert robot.said == ["Could you open it?"]


def test_the_person_seen_finishing_the_task_ends_it_in_success():
    everything = WorldReport(done_by_human=tuple(range(len(POUR.steps))))
    c = episode(SeeingRobot([], [everything]))
    assert c.termination is Termination.SUCCESS
    assert all(a is Agent.HUMAN for a in c.done_by)


def test_the_operators_gate_passes_on_what_the_robot_sees_says_and_cancels():
    from micobot.executors import OperatorGate

    class CancellableRobot(SeeingRobot):
        def __init__(self) -> None:
            super().__init__([], [WorldReport(done_by_human=(0,))])
            self.cancels: list[str] = []

        def cancel(self, reason: str) -> None:
            self.cancels.append(reason)

    inner = CancellableRobot()
    gate = OperatorGate(inner, lambda step: True)
    c = Collaboration(POUR, layout_task(POUR), ScriptedHuman(), robot=gate)
    c.reset(0)
    assert c.done_by[0] is Agent.HUMAN  # seen through the gate
    c.step(RobotAction.say(Move.ASK, "Could you?", human_steps=(3,)))
    assert inner.said == ["Could you?"]
    gate.cancel("stop")
    assert inner.cancels == ["stop"]
