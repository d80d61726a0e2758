"""MICoBot's dialog stack in the simulator: the paper's exchange, ablations, faults, any text."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from micobot.agent import Agent
from micobot.dialog.acts import HumanAct, RobotAct, Speaker, Utterance
from micobot.executors import OperatorGate, SimulatedSkills
from micobot.interaction import HumanTurn
from micobot.program.api import Program
from micobot.program.metaplanner import Context, OfflineMetaPlanner
from micobot.program.sandbox import Sandbox
from micobot.robot import MicobotPolicy
from micobot.sim import Collaboration, HumanProfile, OfflineHuman, layout_task, run_episode
from micobot.taskfile import load_task

TASK = load_task("pour_package")
LAYOUT = layout_task(TASK)


@pytest.fixture(scope="module")
def sandbox():
    with Sandbox() as box:
        yield box


class AppendixBHuman:
    """Replays the shape of the paper's Appendix B exchange on pour_package."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def reset(self, task, rng):
        self.lines = []

    def _say(self, act: HumanAct, text: str, commits: tuple[int, ...] = ()) -> HumanTurn:
        self.lines.append(act.value)
        return HumanTurn(Utterance(Speaker.HUMAN, act, text), commits)

    def respond(self, view):
        said = view.robot_utterance
        if said is None:
            if view.robot_did == 2 and view.robot_succeeded:
                return self._say(HumanAct.SMALLTALK, "Thanks for bringing the scissors!")
            return HumanTurn()
        if said.act in (RobotAct.ASK_FOR_HELP, RobotAct.EXPLAIN_INCAPABILITY):
            return self._say(HumanAct.INFORM, "There are no scissors on the coffee table.")
        if said.act is RobotAct.PROPOSE_SPLIT:
            return self._say(
                HumanAct.REQUEST_ROBOT,
                "I think you should bring the scissors, and then you should use the scissors to "
                "open the package.",
            )
        if said.act is RobotAct.RESPOND and said.accept is False:
            return self._say(
                HumanAct.PROPOSE_SPLIT,
                "Ok, if you bring the scissors, then I will open the package with the scissors.",
                commits=(3,),
            )
        return HumanTurn()


def test_the_paper_exchange_ends_in_the_agreed_division_of_labour(sandbox):
    human = AppendixBHuman()
    sim = Collaboration(TASK, LAYOUT, human)
    policy = MicobotPolicy(TASK, runner=sandbox)
    for seed in range(6):  # the robot's own failures are random; most seeds succeed
        result = run_episode(sim, policy, seed)
        robot_acts = [
            e.act for e in result.events if e.speaker is Speaker.ROBOT and e.kind == "say"
        ]
        # As the paper's robot, it opens with a plain request for the whole run, then
        # concedes: it offers to fetch the scissors, saying why it cannot open the package.
        assert robot_acts[:3] == ["ask_for_human_help", "propose_split", "respond_to_human"]
        assert human.lines[:3] == ["inform", "request_robot", "propose_split"]
        if result.summary["success"]:
            assert [a.value if a else None for a in sim.done_by] == ["R", "R", "R", "H", "R"]
            assert result.summary["faults"] == 0
            break
    else:
        pytest.fail("no seed succeeded")


def episodes(policy_kwargs, profile, seeds, sandbox):
    sim = Collaboration(TASK, LAYOUT, OfflineHuman(profile))
    policy = MicobotPolicy(TASK, runner=sandbox, **policy_kwargs)
    return [run_episode(sim, policy, s) for s in seeds]


def answers_to_proposals(results):
    """The robot's acts in reply to the person's proposals (volunteering, requests, splits)."""
    proposals = {"volunteer", "request_robot", "propose_split"}
    out = []
    for r in results:
        said = [e for e in r.events if e.kind == "say"]
        for before, after in itertools.pairwise(said):
            human_proposes = before.speaker is Speaker.HUMAN and before.act in proposals
            if human_proposes and after.speaker is Speaker.ROBOT:
                out.append(after.act)
    return out


def robot_lines(results):
    return [
        e.act for r in results for e in r.events if e.speaker is Speaker.ROBOT and e.kind == "say"
    ]


def test_h_init_the_robot_never_starts_a_dialog(sandbox):
    results = episodes(
        {"initiative": "human"}, HumanProfile(p_help=1.0, initiative=0.5), range(8), sandbox
    )
    assert set(robot_lines(results)) <= {"respond_to_human"}
    assert all(r.summary["robot_initiated"] == 0 for r in results)
    mixed = episodes({}, HumanProfile(p_help=1.0, initiative=0.5), range(8), sandbox)
    assert {"ask_for_human_help", "explain_incapability"} & set(robot_lines(mixed))


def test_r_init_the_robot_does_not_take_up_the_humans_initiative(sandbox):
    results = episodes(
        {"initiative": "robot"}, HumanProfile(p_help=1.0, initiative=0.6), range(8), sandbox
    )
    # the robot does not answer the person's proposals (it may answer a question: "That one
    # failed, try again?" gets "Happy to, I'll bring the bowl")
    replies = answers_to_proposals(results)
    assert replies  # the person did propose
    assert "respond_to_human" not in replies
    mixed = episodes({}, HumanProfile(p_help=1.0, initiative=0.6), range(8), sandbox)
    assert "respond_to_human" in robot_lines(mixed)


def test_without_the_hierarchy_the_robot_asks_for_single_steps(sandbox):
    """The hierarchy is what lets the robot concede part of an abstract step: after a
    refused explanation it offers to fetch the scissors itself ("open the package" is steps
    3 and 4). Without it every request is one step, and there is nothing to split."""
    person = HumanProfile(p_help=0.0)
    flat = episodes({"hierarchy": False}, person, range(8), sandbox)
    tree = episodes({}, person, range(8), sandbox)

    def requests(results):
        asks = ("ask_for_human_help", "explain_incapability", "propose_split")
        return [e for r in results for e in r.events if e.act in asks]

    assert {len(e.human_steps) for e in requests(flat)} == {1}
    assert "propose_split" not in {e.act for e in requests(flat)}
    # with it, a refused request for the whole abstract step is followed by one for strictly
    # less: the robot fetches the scissors (or offers to) and asks only for the cutting
    conceded = 0
    for r in tree:
        asked = [e.human_steps for e in requests([r])]
        conceded += any(set(b) < set(a) for a, b in itertools.pairwise(asked))
    assert conceded
    assert {(2, 3)} <= {e.human_steps for e in requests(tree)}


def test_fixed_p_help_never_moves(sandbox):
    sim = Collaboration(TASK, LAYOUT, OfflineHuman(HumanProfile(p_help=0.0)))
    fixed = MicobotPolicy(TASK, runner=sandbox, fixed_p_help=0.9)
    learning = MicobotPolicy(TASK, runner=sandbox)
    lowest = []
    for seed in range(4):
        run_episode(sim, fixed, seed)
        assert fixed.planner.estimator.history == [0.9] * len(fixed.planner.estimator.history)
        run_episode(sim, learning, seed)
        lowest.append(min(learning.planner.estimator.history))
    assert min(lowest) < 0.5


class BrokenMeta:
    """Writes broken programs the first ``fail`` times, then good ones."""

    def __init__(self, fail: int) -> None:
        self.fail, self.calls, self.good = fail, 0, OfflineMetaPlanner()
        self.saw_utterance: list[bool] = []

    def write(self, context: Context, *, feedback: str | None = None) -> Program:
        self.calls += 1
        self.saw_utterance.append(context.heard is not None)
        if self.calls <= self.fail:
            return Program("import os\n", "while True:\n    pass\n")
        return self.good.write(context, feedback=feedback)


@pytest.mark.parametrize("fail", [1, 3, 5])
def test_fault_recovery_requeries_then_ignores_the_utterance_then_keeps_the_last_good(
    sandbox, fail
):
    policy = MicobotPolicy(TASK, runner=sandbox)
    meta = BrokenMeta(0)
    policy.planner.meta = meta
    sim = Collaboration(TASK, LAYOUT, OfflineHuman(HumanProfile(p_help=1.0)))
    obs = sim.reset(0)
    policy.reset(TASK, np.random.default_rng(0))
    policy.act(obs)  # a good turn first: there is a last good program
    meta.fail, meta.calls = meta.calls + fail, meta.calls
    meta.saw_utterance.clear()
    action = policy.act(obs)
    assert action is not None
    assert policy.planner.faults.faults == fail
    if fail >= 3:  # after 1 + 2 tries, the newest utterance is ignored
        assert meta.saw_utterance[3:] == [False] * len(meta.saw_utterance[3:])


def test_the_operator_gate_blocks_physical_actions(sandbox):
    shown: list[str] = []

    def block(step) -> bool:
        shown.append(str(step.primitive))
        return False

    gate = OperatorGate(SimulatedSkills(TASK), block)
    sim = Collaboration(TASK, LAYOUT, OfflineHuman(HumanProfile(p_help=1.0)), robot=gate)
    result = run_episode(sim, MicobotPolicy(TASK, runner=sandbox), 0)
    assert shown
    assert all(a is not Agent.ROBOT for a in sim.done_by)
    assert gate.blocked == len(shown)
    assert sum(e.kind == "blocked" for e in result.events) == len(shown)
    assert result.summary["termination"] == "max_steps"


def test_the_operator_gate_lets_confirmed_actions_run(sandbox):
    gate = OperatorGate(SimulatedSkills(TASK), lambda step: True)
    sim = Collaboration(TASK, LAYOUT, OfflineHuman(HumanProfile(p_help=1.0)), robot=gate)
    plain = Collaboration(TASK, LAYOUT, OfflineHuman(HumanProfile(p_help=1.0)))
    a = run_episode(sim, MicobotPolicy(TASK, runner=sandbox), 3)
    b = run_episode(plain, MicobotPolicy(TASK, runner=sandbox), 3)
    assert a.summary == b.summary
    assert gate.blocked == 0


@settings(max_examples=40, deadline=None)
@given(
    text=st.text(max_size=200)
    | st.sampled_from(["import os", "__import__('os').system('x')", "'; exit()"])
)
def test_any_utterance_is_handled_and_never_becomes_code(sandbox, text):
    policy = MicobotPolicy(TASK, runner=sandbox)
    policy.reset(TASK, np.random.default_rng(0))
    sim = Collaboration(TASK, LAYOUT, OfflineHuman(HumanProfile()))
    obs = sim.reset(0)
    heard = Utterance(Speaker.HUMAN, HumanAct.OTHER, text)
    obs = type(obs)(obs.state, obs.next_step, obs.done_by, heard, None, 1, 0.0)
    action = policy.act(obs)
    assert action is not None
    program = policy.planner.last_good
    assert program is not None
    words = [w for w in text.split() if len(w) > 3 and not w.isdigit()]
    assert not any(w in program.allocation for w in words)


class DeadSandbox:
    """A sandbox that cannot run anything (its worker will not start)."""

    def run(self, source, inputs, api):
        from micobot.program.sandbox import ProgramFault

        raise ProgramFault("the worker did not start")


def test_a_dead_sandbox_is_never_fatal():
    sim = Collaboration(TASK, LAYOUT, OfflineHuman(HumanProfile(p_help=1.0)))
    policy = MicobotPolicy(TASK, runner=DeadSandbox())
    result = run_episode(sim, policy, 0)
    assert result.summary["faults"] > 0
    assert result.summary["steps_completed"] >= 2  # it still acts on Eq. 1's allocation
    assert any(e.act == "ask_for_human_help" for e in result.events)


def test_p_help_is_compared_with_the_acceptance_rate_so_far(sandbox):
    policy = MicobotPolicy(TASK, runner=sandbox)
    planner = policy.planner
    sim = Collaboration(TASK, LAYOUT, OfflineHuman(HumanProfile()))
    obs = sim.reset(0)
    for text in ("Sure, I'll do it.", "No, I am busy, do it yourself.", "Not now."):
        planner.dialog.pending = (3,)
        planner.turn(text, obs.state, 0, None)
    rates = [rate for _, rate in planner.against_rate]
    assert rates == pytest.approx([1.0, 0.5, 1 / 3])
    estimates = [p for p, _ in planner.against_rate]
    assert estimates[0] > estimates[1] > estimates[2]


@pytest.mark.parametrize(
    ("agreed", "untied"),
    [((3,), True), ((2, 3), False), ((2,), True)],
)
def test_agreeing_to_part_of_an_abstract_step_splits_it(agreed, untied):
    """The abstract step "Open package" is steps 3 and 4 (2 and 3 from 0). Saying yes to
    the cut alone, as asked after an explanation, leaves fetching the scissors to Eq. 1,
    not to the bundle; yes to the scissors alone leaves the cut to whoever Eq. 1 says."""
    from micobot.dialog.understanding import Parse

    heard = Parse(HumanAct.ACCEPT, human_steps=agreed)
    program = OfflineMetaPlanner().write(Context(TASK, heard, agreed, None))
    assert ("untie(2)" in program.allocation) is untied
    for s in agreed:
        assert f'assign({s + 1}, "H")' in program.allocation


def test_a_person_who_seems_willing_is_asked_only_for_what_the_robot_cannot_do(sandbox):
    """Once p_H is high, the robot explains it cannot cut and asks for the cut alone, not
    for the whole abstract step Eq. 1 gives the person; once agreed it fetches the scissors
    (Eq. 1 at alpha 10 then gives them to R)."""
    sim = Collaboration(TASK, LAYOUT, OfflineHuman(HumanProfile(p_help=1.0)))
    policy = MicobotPolicy(TASK, runner=sandbox, fixed_p_help=0.9)
    for seed in range(6):
        result = run_episode(sim, policy, seed)
        asks = ("ask_for_human_help", "explain_incapability", "propose_split")
        requests = [e for e in result.events if e.speaker is Speaker.ROBOT and e.act in asks]
        assert requests[0].act == "explain_incapability"
        assert requests[0].human_steps == (3,)
        if result.summary["success"]:
            assert [a.value if a else None for a in sim.done_by] == ["R", "R", "R", "H", "R"]
            break
    else:
        pytest.fail("no seed succeeded")


def test_a_reluctant_person_is_asked_for_the_whole_step_and_then_for_strictly_less(sandbox):
    """p_H low: the first request is the abstract step Eq. 1 gives the person (scissors
    and cut); after a refusal the robot concedes the part it can do and asks for the cut
    alone, with its reason, never for the same again."""
    sim = Collaboration(TASK, LAYOUT, OfflineHuman(HumanProfile(p_help=0.0)))
    policy = MicobotPolicy(TASK, runner=sandbox, fixed_p_help=0.2)
    asks = ("ask_for_human_help", "explain_incapability", "propose_split")
    seen = 0
    for seed in range(8):
        result = run_episode(sim, policy, seed)
        requests = [e for e in result.events if e.speaker is Speaker.ROBOT and e.act in asks]
        if len(requests) < 2:
            continue
        seen += 1
        first, second = requests[:2]
        assert first.human_steps == (2, 3)
        assert set(second.human_steps) < set(first.human_steps)
        assert "blade" in second.text or "cut" in second.text
    assert seen


def test_a_refused_step_is_not_asked_for_again_and_again(sandbox):
    """pack_gift_box's last abstract step is the tape (the robot cannot) and the bow. Once the
    person agreed to the tape alone, the bow is no longer theirs by the bundle: before, the
    robot asked a reluctant person for the bow eight times in a row (this seed)."""
    task = load_task("pack_gift_box")
    sim = Collaboration(task, layout_task(task), OfflineHuman(HumanProfile(p_help=0.3)))
    policy = MicobotPolicy(task, runner=sandbox)
    for seed in (2098422079, *range(10)):
        result = run_episode(sim, policy, seed)
        asked: dict[int, int] = {}
        for e in result.events:
            if e.speaker is Speaker.ROBOT and e.kind == "say" and e.act != "respond_to_human":
                for s in e.human_steps:
                    asked[s] = asked.get(s, 0) + 1
        assert max(asked.values(), default=0) <= 3, (seed, asked)


def planner_of(name: str = "pour_package", *, doubting: bool = False):
    """A task and MICoBot's planner for it; ``doubting``: with a parser whose verifier
    doubts every reading, so that every answer is ``unclear`` (what the robot then does
    is the planner's, whatever the parser's calibration)."""
    from micobot.dialog.understanding import OfflineParser
    from micobot.dialog.verifier import Verifier
    from micobot.robot import MicobotPolicy

    task = load_task(name)
    parser = OfflineParser(task, verify=Verifier({}, -5.0, 0.5, {})) if doubting else None
    return task, MicobotPolicy(task, parser=parser).planner


def state_at(task, done: int):
    """The state after the plan's first ``done`` steps."""
    from micobot.world import World

    world = World(task)
    state = world.initial_state()
    for step in task.steps[:done]:
        state = world.apply(state, step.primitive, step=step)
    return state


def test_an_unclear_line_is_confirmed_before_anyone_is_committed():
    from micobot.interaction import Move

    task, planner = planner_of(doubting=True)
    state = state_at(task, 2)
    first = planner.turn(None, state, 2, None)
    assert first.move in (Move.ASK, Move.EXPLAIN)  # the package: the robot cannot cut it
    before = set(planner.constraints)
    checked = planner.turn("Sure, I'm busy.", state, 2, None)
    assert planner.record is not None
    assert planner.record.heard is not None
    assert planner.record.heard.act.value == "unclear"
    assert checked.move is Move.CONFIRM
    assert checked.human_steps == first.human_steps
    assert set(planner.constraints) == before  # nobody committed to anything yet


def test_a_question_is_answered_and_the_request_stays_pending():
    from micobot.interaction import Move

    task, planner = planner_of()
    state = state_at(task, 2)
    asked = planner.turn(None, state, 2, None)
    answer = planner.turn("Which scissors do you mean?", state, 2, None)
    assert answer.move is Move.ANSWER
    assert planner.dialog.pending == asked.human_steps


def test_not_what_i_said_takes_back_a_commitment_not_yet_acted_on():
    from micobot.constraints import Assign
    from micobot.world import World

    task, planner = planner_of()
    state = World(task).initial_state()
    planner.turn(None, state, 0, None)
    planner.turn("I'll bring the bowl and the package.", state, 0, None)
    assert any(isinstance(c, Assign) and c.step == 0 for c in planner.constraints)
    planner.turn("No, that's not what I said.", state, 0, None)
    assert not any(isinstance(c, Assign) and c.step == 0 for c in planner.constraints)


def test_silence_is_an_answer_the_same_request_is_not_made_a_fourth_time():
    from micobot.interaction import Move

    task, planner = planner_of()
    state = state_at(task, 3)  # the cut is next: the robot cannot do it
    moves = [planner.turn(None, state, 3, None) for _ in range(8)]
    requests = [(m.move, m.human_steps) for m in moves if m.move.spec.asks]
    assert requests  # it does ask
    runs, last, run = [], None, 0
    for m in moves:
        key = (m.move, m.human_steps) if m.move.spec.asks else None
        run = run + 1 if key is not None and key == last else 1
        last = key
        runs.append(run)
    assert max(runs) <= 3  # the first time and two repeats, then it waits
    assert Move.WAIT in [m.move for m in moves[3:]]


def test_the_robot_never_confirms_or_answers_about_a_step_already_done():
    from micobot.interaction import Move

    task, planner = planner_of(doubting=True)
    asked = planner.turn(None, state_at(task, 2), 2, None)
    assert 2 in asked.human_steps or 3 in asked.human_steps
    planner.dialog.pending = (2, 3)  # asked for the scissors and the cut; the scissors got done
    checked = planner.turn("Sure, I'm busy.", state_at(task, 3), 3, None)
    assert checked.move is Move.CONFIRM
    assert checked.human_steps == (3,)  # not the scissors, which are on the table
    planner.parser = planner_of()[1].parser  # a question, read as one
    planner.dialog.pending = (2, 3)
    answer = planner.turn("Which one do you mean?", state_at(task, 3), 3, None)
    assert answer.move is Move.ANSWER
    assert answer.human_steps == (3,)


class AlwaysFails:
    """A robot whose every physical attempt fails (a broken gripper)."""

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def execute(self, step, travel_s: float):
        from micobot.executors import Outcome, Status

        return Outcome(Status.FAILURE, travel_s + step.robot.duration_s)


def failures_in_a_row(result) -> int:
    best = run = 0
    last = None
    for e in result.events:
        if e.kind == "fail":
            run = run + 1 if e.step == last else 1
            last = e.step
            best = max(best, run)
        elif e.kind == "do":
            run, last = 0, None
    return best


@pytest.mark.parametrize("learn", [True, False])
def test_a_robot_that_keeps_failing_asks_for_help_instead_of_retrying_blindly(sandbox, learn):
    """The robot fails every attempt. With experience, Q_R of the step it failed falls until
    Eq. 1 gives the step to the (willing) person, who is asked and does it; the paper's fixed
    Q_R keeps trying the same step."""
    sim = Collaboration(TASK, LAYOUT, OfflineHuman(HumanProfile(p_help=1.0)), robot=AlwaysFails())
    policy = MicobotPolicy(TASK, runner=sandbox, learn=learn)
    result = run_episode(sim, policy, 0)
    if learn:
        assert failures_in_a_row(result) <= 3
        assert sim.done_by[0] is Agent.HUMAN  # the bowl: asked for, and brought
        assert policy.experience is not None
        assert policy.experience.attempts[0][1] >= 1
    else:
        assert failures_in_a_row(result) >= 6
        assert policy.experience is None


def test_every_part_of_a_compound_proposal_gets_its_reply():
    """ "You bring the bowl, open the package, and I'll bring the scissors": the robot takes
    the bowl, says it cannot open the package, and thanks the person for the scissors, in
    one line (before, it answered only the part it could not do)."""
    from micobot.dialog.phrasing import TemplateGeneration
    from micobot.executors import VerbalExecutor
    from micobot.interaction import Move
    from micobot.world import World

    task, planner = planner_of()
    state = World(task).initial_state()
    said = "You bring the bowl and open the package, and I'll bring the scissors."
    decision = planner.turn(said, state, 0, None)
    assert planner.record is not None
    heard = planner.record.heard
    assert heard is not None
    assert heard.act.value == "propose_split"
    assert [p.move for p in decision.parts] == [Move.ACCEPT, Move.REJECT, Move.ACCEPT]
    assert decision.robot_steps == (0,)  # the bowl, taken on
    assert decision.human_steps == (3,)  # the cut, refused
    action = VerbalExecutor(TemplateGeneration(task)).execute(decision, 0, np.random.default_rng(0))
    assert action.utterance is not None
    text = action.utterance.text.lower()
    assert "bowl" in text
    assert "open the package" in text
    assert "thank" in text


def test_only_respond_may_be_called_once_per_part():
    from micobot.errors import ProgramError
    from micobot.program.api import decision_from_calls
    from micobot.program.sandbox import Call

    task = load_task("pour_package")
    both = decision_from_calls([Call("respond", (True, [1])), Call("respond", (False, [4]))], task)
    assert both.robot_steps == (0,)
    assert both.human_steps == (3,)
    with pytest.raises(ProgramError, match="exactly one"):
        decision_from_calls([Call("ask", ([1],)), Call("respond", (True, [1]))], task)


def test_constraints_too_large_to_solve_with_no_program_running_are_not_fatal():
    """The sandbox is down and the constraints so far overflow the exact solver: the turn
    still decides, on the plan's own constraints, and says so in its faults."""
    from micobot.constraints import AtMost, ConstraintSet
    from micobot.world import World

    task = load_task("serve_dinner")
    policy = MicobotPolicy(task, runner=DeadSandbox())
    planner = policy.planner
    # Steps 1-6 and 24-28 are the only ones both agents may do; a cap on one of each
    # spans steps 6 to 24, so all 30 are axes of the tables at once (caps on disjoint
    # windows of steps would be solved one window at a time).
    caps = [
        AtMost(Agent.HUMAN, 1, frozenset({a, b}), said_at=1)
        for a in range(6)
        for b in range(23, 28)
    ]
    planner.constraints = ConstraintSet([*planner.constraints, *caps])
    decision = planner.turn(None, World(task).initial_state(), 0, None)
    assert decision is not None
    assert any("cannot be solved" in m for m in planner.faults.messages)
    assert not any(isinstance(c, AtMost) for c in planner.constraints)
