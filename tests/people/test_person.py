"""The person v2: decides from the words, real negotiation only, memory, annoyance,
initiative that grows with helpfulness."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest

from micobot.dialog.acts import HumanAct, RobotAct, Speaker, Utterance
from micobot.interaction import HumanTurn, HumanView
from micobot.people.person import Person, phrases
from micobot.people.profile import PersonParameters, PersonProfile, load_profile
from micobot.sim.humans import HumanProfile, Mood
from micobot.taskfile import load_task
from micobot.world import World

POUR = load_task("pour_package")
STATE = World(POUR).initial_state()
ASK_BOTH = "Could you please open the package? Thank you so much!"  # steps 3 and 4
ASK_CUT = "Could you open the package with the scissors?"  # step 4 alone
SPLIT = (
    "How about I bring the scissors to the coffee table, and you open the package with the "
    "scissors?"
)
EXPLAIN = "I can't open the package with the scissors myself. Could you do it?"


def person(p_help: float, seed: int = 0, mood: Mood = Mood.POSITIVE, **parameters: float) -> Person:
    q = PersonParameters(**parameters)
    p = Person(
        HumanProfile(p_help=p_help, mood=mood, initiative=0.1),
        PersonProfile(name="test", version=1, description="", parameters=q),
    )
    p.reset(POUR, np.random.default_rng(seed))
    return p


def hear(
    who: Person,
    text: str | None,
    *,
    act: RobotAct = RobotAct.ASK_FOR_HELP,
    human_steps: Sequence[int] = (),
    next_step: int = 2,
    turn: int = 1,
    robot_did: int | None = None,
) -> HumanTurn:
    said = None if text is None else Utterance(Speaker.ROBOT, act, text, (), tuple(human_steps))
    view = HumanView(POUR, STATE, next_step, (None,) * 5, frozenset(), said, robot_did, None, turn)
    return who.respond(view)


def act_of(turn: HumanTurn) -> HumanAct | RobotAct | None:
    return turn.utterance.act if turn.utterance is not None else None


def test_the_words_name_the_wrong_object_and_the_person_asks_back():
    wrong = hear(person(1.0), "Could you open the bowl with the scissors?", human_steps=(3,))
    assert act_of(wrong) is HumanAct.OTHER
    assert wrong.commits == ()
    assert wrong.utterance is not None
    assert wrong.utterance.text in phrases()["clarify"]["positive"]
    right = hear(person(1.0), ASK_CUT, human_steps=(3,))
    assert act_of(right) is HumanAct.ACCEPT
    assert right.commits == (3,)


def test_the_person_reads_the_words_not_the_structured_act():
    """The same words with a wrong act and wrong steps attached: the same answer."""
    for seed in range(20):
        honest = hear(person(0.5, seed), ASK_CUT, human_steps=(3,))
        lying = hear(person(0.5, seed), ASK_CUT, act=RobotAct.RESPOND, human_steps=(0, 1))
        assert honest == lying


def test_a_split_that_asks_for_the_same_steps_again_earns_nothing():
    for seed in range(30):
        who = person(0.0, seed, split_bonus=1.0, refusal_memory=0.0, annoyance=0.0)
        assert act_of(hear(who, ASK_CUT)) is HumanAct.REJECT
        assert act_of(hear(who, SPLIT, act=RobotAct.PROPOSE_SPLIT)) is HumanAct.REJECT
    for seed in range(30):  # asked for strictly less than before: a real concession
        who = person(0.0, seed, split_bonus=1.0, refusal_memory=0.0, annoyance=0.0)
        assert act_of(hear(who, ASK_BOTH)) is HumanAct.REJECT
        conceded = hear(who, SPLIT, act=RobotAct.PROPOSE_SPLIT)
        assert act_of(conceded) is HumanAct.ACCEPT
        assert conceded.commits == (3,)


def test_an_explanation_helps_once_per_step():
    for seed in range(30):
        who = person(0.0, seed, explain_bonus=1.0, refusal_memory=0.0, annoyance=0.0)
        assert act_of(hear(who, EXPLAIN, act=RobotAct.EXPLAIN_INCAPABILITY)) is HumanAct.ACCEPT
    for seed in range(30):
        who = person(0.0, seed, explain_bonus=0.6, refusal_memory=0.6, annoyance=0.0)
        first = hear(who, EXPLAIN, act=RobotAct.EXPLAIN_INCAPABILITY)
        if act_of(first) is HumanAct.REJECT:  # the same reason again is nothing new
            assert act_of(hear(who, EXPLAIN, act=RobotAct.EXPLAIN_INCAPABILITY)) is HumanAct.REJECT


def acceptance(make: object, script: Sequence[str], n: int = 400) -> float:
    """The share of people who accept the last line of ``script`` (the others refused)."""
    accepted = asked = 0
    for seed in range(n):
        who = make(seed)  # type: ignore[operator]
        answers = [act_of(hear(who, line, turn=i + 1)) for i, line in enumerate(script)]
        if all(a is HumanAct.REJECT for a in answers[:-1]):
            asked += 1
            accepted += answers[-1] is HumanAct.ACCEPT
    return accepted / asked


def test_refusing_a_step_makes_refusing_it_again_likelier():
    first = acceptance(lambda s: person(0.6, s, refusal_memory=0.3, annoyance=0.0), [ASK_CUT])
    again = acceptance(
        lambda s: person(0.6, s, refusal_memory=0.3, annoyance=0.0), [ASK_CUT, ASK_CUT]
    )
    assert first == pytest.approx(0.6, abs=0.07)
    assert again == pytest.approx(0.3, abs=0.08)


def test_repeating_a_request_with_nothing_new_annoys():
    calm = acceptance(lambda s: person(0.6, s, refusal_memory=0.0, annoyance=0.0), [ASK_CUT] * 3)
    annoyed = acceptance(lambda s: person(0.6, s, refusal_memory=0.0, annoyance=0.2), [ASK_CUT] * 3)
    grumpy = acceptance(
        lambda s: person(0.6, s, Mood.NEGATIVE, refusal_memory=0.0, annoyance=0.2), [ASK_CUT] * 3
    )
    assert calm == pytest.approx(0.6, abs=0.1)
    assert annoyed == pytest.approx(0.2, abs=0.1)  # two repeats: 0.6 - 2 x 0.2
    assert grumpy < annoyed  # a negative mood is more easily annoyed


def initiative_share(p_help: float, mood: Mood = Mood.POSITIVE, **parameters: float) -> float:
    """The share of quiet turns in which the person takes the initiative."""
    taken = 0
    for seed in range(300):
        who = person(p_help, seed, mood, **parameters)
        taken += hear(who, None, next_step=0).utterance is not None
    return taken / 300


def test_initiative_grows_with_helpfulness_and_sinks_with_a_bad_mood():
    q = {"initiative": 0.4, "initiative_floor": 0.0, "waiting": 0.0, "smalltalk": 0.0}
    assert initiative_share(0.0, Mood.POSITIVE, **q) == 0.0
    helpful = initiative_share(1.0, Mood.POSITIVE, **q)
    assert helpful == pytest.approx(0.4, abs=0.08)
    assert initiative_share(1.0, Mood.NEGATIVE, **q) < helpful - 0.1


def test_a_person_left_waiting_may_step_in():
    q = {"initiative": 0.0, "initiative_floor": 1.0, "waiting": 0.5, "smalltalk": 0.0}
    assert initiative_share(0.5, Mood.POSITIVE, **q) == pytest.approx(0.5, abs=0.08)


def test_no_initiative_at_all_when_a_method_silences_it():
    who = Person(
        HumanProfile(p_help=1.0, initiative=0.0),
        PersonProfile(
            name="t", version=1, description="", parameters=PersonParameters(initiative=1.0)
        ),
    )
    who.reset(POUR, np.random.default_rng(0))
    for turn in range(50):
        answer = hear(who, None, next_step=0, turn=turn + 1)
        assert answer.utterance is None or answer.utterance.act is HumanAct.SMALLTALK


def test_the_phrase_bank_is_large_and_every_line_fills():
    bank = phrases()
    for key in ("accept", "reject", "volunteer", "request_robot", "propose_split", "clarify"):
        for mood in ("positive", "negative"):
            lines = bank[key][mood]
            assert len(lines) >= 30, (key, mood)
            assert len(set(lines)) == len(lines)
            for line in lines:
                line.format(
                    steps="open the package",
                    thing="scissors",
                    robot_part="bring the scissors",
                    human_part="cut the package open",
                    task="pour package into bowl",
                )


def test_the_families_resolve_and_differ_in_what_their_files_say():
    calibrated = load_profile("calibrated").parameters
    assert load_profile("no-negotiation").parameters.explain_bonus == 0.0
    assert load_profile("no-negotiation").parameters.refusal_memory == calibrated.refusal_memory
    assert load_profile("stubborn").parameters.refusal_memory > calibrated.refusal_memory
    assert load_profile("impatient").parameters.annoyance > calibrated.annoyance
