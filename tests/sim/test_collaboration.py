"""Episode dynamics with scripted humans and scripted robots: every termination, timing,
the human's work, invalid moves, determinism and the JSONL log."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from micobot.agent import Agent
from micobot.dialog.acts import HumanAct, RobotAct, Speaker, Utterance
from micobot.interaction import (
    HumanTurn,
    HumanView,
    Move,
    RobotAction,
    SimulatedHuman,
    Termination,
)
from micobot.robot import AskForHelpPolicy
from micobot.sim import Collaboration, HumanProfile, OfflineHuman, layout_task, run_episode
from micobot.task import Task
from micobot.taskfile import builtin_task_text, load_task, parse_task

POUR = load_task("pour_package")
OPEN_PACKAGE = 3  # pour_package's step 4 (0-based 3): the robot cannot cut the package open
ROBOT_LINE = "robot: {success: 0.9, duration_s: 25.0, recoverable: true}"


# -- scripted humans ----------------------------------------------------------------------


class ScriptedHuman:
    """Says nothing unless asked; accepts (and commits to) requests while ``accepts`` says so."""

    def __init__(self, accepts: bool | list[bool] = True, opening: str | None = None) -> None:
        self.accepts = accepts
        self.opening = opening
        self.views: list[HumanView] = []
        self.resets = 0

    def reset(self, task: Task, rng: np.random.Generator) -> Utterance | None:
        self.resets += 1
        self.views = []
        if self.opening is None:
            return None
        return Utterance(Speaker.HUMAN, HumanAct.OTHER, self.opening)

    def respond(self, view: HumanView) -> HumanTurn:
        self.views.append(view)
        said = view.robot_utterance
        if said is None or not said.human_steps:
            return HumanTurn()
        yes = self.accepts.pop(0) if isinstance(self.accepts, list) else self.accepts
        steps = said.human_steps
        if yes:
            return HumanTurn(
                Utterance(Speaker.HUMAN, HumanAct.ACCEPT, "Sure.", human_steps=steps),
                commits=steps,
            )
        return HumanTurn(Utterance(Speaker.HUMAN, HumanAct.REJECT, "No.", human_steps=steps))


class SilentHuman:
    """Never says or does anything."""

    def reset(self, task: Task, rng: np.random.Generator) -> Utterance | None:
        return None

    def respond(self, view: HumanView) -> HumanTurn:
        return HumanTurn()


def _protocol_check(h: SimulatedHuman) -> SimulatedHuman:
    return h


_protocol_check(ScriptedHuman())
_protocol_check(SilentHuman())


def collab(
    task: Task = POUR, human: SimulatedHuman | None = None, max_steps: int | None = None
) -> Collaboration:
    c = Collaboration(task, layout_task(task), human or ScriptedHuman(), max_steps=max_steps)
    c.reset(0)
    return c


def ended(c: Collaboration) -> Termination | None:
    """The termination, read through a call so that type narrowing does not stick."""
    return c.termination


def ask(*steps: int, act: Move = Move.ASK) -> RobotAction:
    return RobotAction.say(act, "Could you please do this for me?", human_steps=steps)


def with_capability(task_name: str, occurrence: int, new: str, old: str = ROBOT_LINE) -> Task:
    """A built-in task with the ``occurrence``-th (0-based) ``old`` capability replaced."""
    text = builtin_task_text(task_name)
    parts = text.split(old)
    assert len(parts) > occurrence + 1, "the built-in changed: update the test"
    head = old.join(parts[: occurrence + 1])
    tail = old.join(parts[occurrence + 1 :])
    return parse_task(head + new + tail, f"{task_name}-modified.yaml")


def first_failing_seed(c: Collaboration, step: int) -> int:
    for seed in range(200):
        c.reset(seed)
        c.step(RobotAction.do(step))
        if c.done_by[step] is None:
            return seed
    raise AssertionError("no seed makes the robot fail")


# -- terminations -------------------------------------------------------------------------


def test_success_when_every_step_is_done():
    c = collab()
    obs = c.step(ask(0, 1, 2, 3, 4))
    assert ended(c) is Termination.SUCCESS
    assert c.finished
    assert c.summary()["termination"] == "success"
    assert c.summary()["success"] is True
    assert obs.next_step == 5
    assert obs.done_by == (Agent.HUMAN,) * 5
    assert c.summary()["steps_completed"] == 5


def test_success_when_the_robot_does_the_last_step():
    c = collab()
    c.step(ask(0, 1, 2, 3))
    assert ended(c) is None
    c.step(RobotAction.do(4))  # the pour is unrecoverable: one attempt ends the episode
    assert ended(c) in (Termination.SUCCESS, Termination.IRRECOVERABLE_FAILURE)
    assert (c.done_by[4] is Agent.ROBOT) == (ended(c) is Termination.SUCCESS)


def test_irrecoverable_failure_of_a_step_the_robot_cannot_do():
    task = with_capability(
        "pour_package", 0, "robot: {success: 0.0, duration_s: 25.0, recoverable: false}"
    )
    assert task.steps[0].robot.success == 0.0
    assert task.steps[0].robot.recoverable is False
    c = collab(task, SilentHuman())
    obs = c.step(RobotAction.do(0))
    assert obs.last_result == "failure"
    assert ended(c) is Termination.IRRECOVERABLE_FAILURE
    assert c.summary()["termination"] == "irrecoverable_failure"
    assert c.summary()["success"] is False
    with pytest.raises(RuntimeError):
        c.step(RobotAction.wait())


def test_irrecoverable_failure_of_the_real_pour_ends_the_episode():
    """pour_package's step 5 spills on failure (p = 0.85): some seeds end there."""
    c = collab(POUR, ScriptedHuman())
    outcomes = {}
    for seed in range(40):
        c.reset(seed)
        c.step(ask(0, 1, 2, 3))
        c.step(RobotAction.do(4))
        outcomes[seed] = ended(c)
        assert c.finished
        if c.done_by[4] is None:
            assert ended(c) is Termination.IRRECOVERABLE_FAILURE
            assert c.summary()["termination"] == "irrecoverable_failure"
        else:
            assert ended(c) is Termination.SUCCESS
    assert Termination.IRRECOVERABLE_FAILURE in outcomes.values()
    assert Termination.SUCCESS in outcomes.values()


def test_infeasible_twice_in_a_row():
    c = collab(POUR, ScriptedHuman())
    c.step(ask(0, 1, 2))
    assert c.next_step == OPEN_PACKAGE
    obs = c.step(RobotAction.do(OPEN_PACKAGE))
    assert obs.last_result == "failure"
    assert ended(c) is None
    c.step(RobotAction.do(OPEN_PACKAGE))
    assert ended(c) is Termination.INFEASIBLE_TWICE
    assert c.summary()["termination"] == "infeasible_twice"
    assert c.summary()["steps_completed"] == 3


@pytest.mark.parametrize(
    "between",
    [RobotAction.wait(), RobotAction.say(Move.ASK, "Hmm.")],
    ids=["wait", "say"],
)
def test_infeasible_attempts_not_in_a_row_do_not_end_the_episode(between):
    c = collab(POUR, ScriptedHuman())
    c.step(ask(0, 1, 2))
    c.step(RobotAction.do(OPEN_PACKAGE))
    c.step(between)
    c.step(RobotAction.do(OPEN_PACKAGE))
    assert ended(c) is None
    c.step(RobotAction.do(OPEN_PACKAGE))
    assert ended(c) is Termination.INFEASIBLE_TWICE


def test_human_refused_twice():
    human = ScriptedHuman(accepts=[True, False, False])
    c = collab(POUR, human)
    c.step(ask(0, 1, 2))
    c.step(ask(OPEN_PACKAGE))
    assert ended(c) is None
    c.step(ask(OPEN_PACKAGE, act=Move.EXPLAIN))
    assert ended(c) is Termination.HUMAN_REFUSED_TWICE
    summary = c.summary()
    assert summary["termination"] == "human_refused_twice"
    assert summary["help_requests"] == 3
    assert summary["initial_acceptance"] == pytest.approx(0.5)  # step 1 yes, step 4 no
    assert summary["acceptance_after_negotiation"] == pytest.approx(0.5)


def test_refusing_a_step_the_robot_can_do_never_ends_the_episode():
    c = collab(POUR, ScriptedHuman(accepts=False))
    for _ in range(5):
        c.step(ask(0))
    assert ended(c) is None
    assert c.counters.refusals == {}


def test_max_steps_after_4t_waits():
    c = collab(POUR, SilentHuman())
    assert c.max_steps == 4 * len(POUR.steps) == 20
    for turn in range(1, 20):
        obs = c.step(RobotAction.wait())
        assert obs.turn == turn
        assert ended(c) is None
    c.step(RobotAction.wait())
    assert ended(c) is Termination.MAX_STEPS
    assert c.summary()["termination"] == "max_steps"
    assert c.summary()["turns"] == 20
    assert c.summary()["steps_completed"] == 0
    with pytest.raises(RuntimeError, match="reset"):
        c.step(RobotAction.wait())


def test_max_steps_can_be_set():
    c = collab(POUR, SilentHuman(), max_steps=3)
    for _ in range(3):
        c.step(RobotAction.wait())
    assert ended(c) is Termination.MAX_STEPS


# -- the human's work -----------------------------------------------------------------------


def test_an_accepting_human_does_the_steps_in_order_within_the_step():
    c = collab(POUR, ScriptedHuman())
    layout = c.layout
    obs = c.step(ask(0, 1))
    assert obs.turn == 1
    assert obs.done_by == (Agent.HUMAN, Agent.HUMAN, None, None, None)
    assert obs.next_step == 2
    assert obs.state.locations["bowl"] == "coffee_table"
    assert obs.state.locations["package"] == "coffee_table"
    assert obs.state.human == "coffee_table"
    assert obs.state.robot == "robot_start"
    # Walking: couch -> counter -> table (bowl), then table -> counter -> table (package).
    cells = (
        layout.cells_between("couch", "kitchen_counter")
        + layout.cells_between("kitchen_counter", "coffee_table")
        + layout.cells_between("coffee_table", "kitchen_counter")
        + layout.cells_between("kitchen_counter", "coffee_table")
    )
    walking = cells * layout.cell_m / POUR.human_speed_m_s
    stationary = POUR.steps[0].human_s + POUR.steps[1].human_s
    assert c.human_effort_s > 0
    assert c.human_effort_s == pytest.approx(walking + stationary)
    assert c.summary()["human_effort_s"] == pytest.approx(walking + stationary, abs=1e-3)
    assert c.summary()["human_steps"] == 2
    assert c.robot_busy_s == 0.0
    does = [e for e in c.events if e.kind == "do"]
    assert [(e.speaker, e.step) for e in does] == [(Speaker.HUMAN, 0), (Speaker.HUMAN, 1)]


def test_the_human_waits_for_earlier_steps_before_doing_a_committed_one():
    c = collab(POUR, ScriptedHuman())
    c.step(ask(1))  # step 2 accepted while step 1 is still to do
    assert c.done_by == [None] * 5
    assert c.committed == {1}
    assert c.human_effort_s == 0.0
    for _ in range(30):
        obs = c.step(RobotAction.do(0))
        if obs.last_result == "success":
            break
    # The robot did step 1; the human did step 2 in the same environment step.
    assert obs.done_by[:2] == (Agent.ROBOT, Agent.HUMAN)
    assert obs.next_step == 2
    assert c.committed == set()
    assert c.human_effort_s > 0


def test_robot_success_costs_travel_plus_manipulation():
    c = collab(POUR, SilentHuman())
    for seed in range(50):
        c.reset(seed)
        obs = c.step(RobotAction.do(0))
        if obs.last_result == "success":
            break
    layout = c.layout
    cells = layout.cells_between("robot_start", "kitchen_counter") + layout.cells_between(
        "kitchen_counter", "coffee_table"
    )
    expected = cells * layout.cell_m / POUR.robot_speed_m_s + POUR.steps[0].robot.duration_s
    assert obs.time_s == pytest.approx(expected)
    assert c.robot_busy_s == pytest.approx(expected)
    assert obs.state.robot == "coffee_table"
    assert obs.state.locations["bowl"] == "coffee_table"
    assert obs.done_by[0] is Agent.ROBOT


def test_a_failed_recoverable_attempt_changes_nothing_but_costs_the_timeout():
    task = with_capability(
        "pour_package", 0, "robot: {success: 0.5, duration_s: 25.0, recoverable: true}"
    )
    c = collab(task, SilentHuman())
    seed = first_failing_seed(c, 0)
    c.reset(seed)
    before = c.state
    obs = c.step(RobotAction.do(0))
    assert obs.last_result == "failure"
    assert ended(c) is None
    assert obs.state.locations == before.locations
    assert obs.state.flags == before.flags
    assert obs.state.human == before.human
    assert obs.next_step == 0
    assert obs.done_by == (None,) * 5
    assert obs.time_s == pytest.approx(task.timeout_s)
    assert c.robot_busy_s == pytest.approx(task.timeout_s)
    fails = [e for e in c.events if e.kind == "fail"]
    assert len(fails) == 1
    assert fails[0].step == 0
    # The step can be tried again.
    for _ in range(50):
        obs = c.step(RobotAction.do(0))
        if obs.last_result == "success":
            break
    assert obs.done_by[0] is Agent.ROBOT


def test_a_do_on_a_step_that_is_not_next_is_invalid_and_changes_nothing():
    c = collab(POUR, ScriptedHuman())
    c.step(ask(0))
    state, time_s, events = c.state, c.time_s, len(c.events)
    for wrong in (3, 2, 0, 4):  # ahead, the infeasible one, already done, the last
        obs = c.step(RobotAction.do(wrong))
        assert obs.last_result == "invalid", wrong
        assert obs.state == state
        assert obs.next_step == 1
        assert obs.done_by == (Agent.HUMAN, None, None, None, None)
        assert obs.time_s == time_s
        assert ended(c) is None
    new = c.events[events:]
    assert [e.kind for e in new] == ["fail"] * 4
    assert all(e.speaker is Speaker.ROBOT for e in new)
    assert new[0].text == "cannot do step 4: step 2 is next"  # steps numbered as people do
    assert c.robot_busy_s == 0.0
    # nothing happened that the person could see: no failure to tell the robot about
    seen = c.human.views[-4:]  # type: ignore[attr-defined]
    assert all(v.robot_did is None and v.robot_succeeded is None for v in seen)


def test_speech_takes_time_by_the_word_and_waiting_takes_its_declared_seconds():
    c = collab(POUR, SilentHuman())
    c.step(RobotAction.wait())
    assert c.time_s == c.wait_s > 0
    c.step(RobotAction.say(Move.ASK, "one two three four"))
    assert c.time_s == pytest.approx(c.wait_s + 4 * c.speech_s_per_word)


def test_the_human_sees_what_the_robot_said_and_did():
    human = ScriptedHuman(opening="Hello there.")
    c = collab(POUR, human)
    assert c.observe(None).human_utterance is not None
    assert c.events[0].speaker is Speaker.HUMAN
    c.step(ask(0, act=Move.PROPOSE_SPLIT))
    c.step(RobotAction.do(1))
    first, second = human.views
    assert first.robot_utterance is not None
    assert first.robot_utterance.act is RobotAct.PROPOSE_SPLIT
    assert first.robot_did is None
    assert first.turn == 1
    assert second.robot_utterance is None
    assert second.robot_did == 1
    assert second.robot_succeeded in (True, False)
    assert second.next_step == (2 if second.robot_succeeded else 1)


# -- determinism and the log ----------------------------------------------------------------


def jsonl(task_name: str, seed: int, profile: HumanProfile) -> tuple[str, dict[str, object]]:
    task = load_task(task_name)
    c = Collaboration(task, layout_task(task), OfflineHuman(profile))
    log = io.StringIO()
    result = run_episode(c, AskForHelpPolicy(task), seed, log=log)
    return log.getvalue(), result.summary


PROFILE = HumanProfile(p_help=0.6, initiative=0.3, silence=0.1)


@pytest.mark.parametrize("task_name", ["pour_package", "assemble_car", "pack_gift_box"])
@pytest.mark.parametrize("seed", [0, 3])
def test_same_seed_same_episode_byte_for_byte(task_name, seed):
    a, _ = jsonl(task_name, seed, PROFILE)
    b, _ = jsonl(task_name, seed, PROFILE)
    assert a == b
    assert len(a.splitlines()) >= 3


def test_reusing_the_objects_gives_the_same_episode():
    task = POUR
    c = Collaboration(task, layout_task(task), OfflineHuman(PROFILE))
    policy = AskForHelpPolicy(task)
    logs = []
    for _ in range(2):
        log = io.StringIO()
        run_episode(c, policy, 4, log=log)
        logs.append(log.getvalue())
    assert logs[0] == logs[1]
    assert logs[0] == jsonl("pour_package", 4, PROFILE)[0]


def test_different_seeds_give_different_logs():
    logs = {jsonl("pour_package", seed, PROFILE)[0] for seed in range(5)}
    assert len(logs) > 1


def test_every_log_line_parses_and_the_last_is_the_summary():
    text, summary = jsonl("assemble_car", 2, PROFILE)
    assert text.endswith("\n")
    records = [json.loads(line) for line in text.splitlines()]
    first, turns, last = records[0], records[1:-1], records[-1]
    assert first["turn"] == 0
    assert first["seed"] == 2
    assert [r["turn"] for r in turns] == list(range(1, len(turns) + 1))
    for r in turns:
        assert {"turn", "time_s", "events", "next_step", "state", "p_help", "allocation"} <= set(r)
        assert set(r["state"]) == {"robot", "human", "done_by"}
        for e in r["events"]:
            assert e["speaker"] in ("robot", "human")
            assert e["kind"] in ("say", "do", "fail")
    assert set(last) == {"summary"}
    assert last["summary"] == json.loads(json.dumps(summary))
    assert last["summary"]["turns"] == len(turns)
    assert last["summary"]["seed"] == 2
    times = [r["time_s"] for r in turns]
    assert times == sorted(times)


class ProposingHuman:
    """Opens with a proposal: the robot to bring the bowl and open the package."""

    def reset(self, task: Task, rng: np.random.Generator) -> Utterance | None:
        return Utterance(
            Speaker.HUMAN,
            HumanAct.REQUEST_ROBOT,
            "You bring the bowl and open the package.",
            robot_steps=(0, OPEN_PACKAGE),
        )

    def respond(self, view: HumanView) -> HumanTurn:
        return HumanTurn()


@pytest.mark.parametrize(
    ("reply", "unanswered"),
    [
        # only the part it cannot do: the bowl is left unanswered
        (RobotAction.say(Move.REJECT, "I can't open it.", human_steps=(OPEN_PACKAGE,)), 1),
        # both parts: one reply takes the bowl and refuses the cut
        (
            RobotAction.say(
                Move.REJECT,
                "Sure, I'll bring the bowl. I can't open the package.",
                robot_steps=(0,),
                human_steps=(OPEN_PACKAGE,),
            ),
            0,
        ),
        # doing the asked step at once answers that part
        (RobotAction.do(0), 1),
    ],
)
def test_unanswered_parts_counts_the_steps_asked_of_the_robot_its_move_left_out(reply, unanswered):
    sim = Collaboration(POUR, layout_task(POUR), ProposingHuman())
    sim.reset(0)
    sim.step(reply)
    sim.step(RobotAction.wait())  # the next move answers nothing new
    assert sim.summary()["unanswered_parts"] == unanswered
