"""The offline simulated human, driven directly through respond(), and its templates."""

from __future__ import annotations

import math
import re
import string

import numpy as np
import pytest

from micobot.dialog.acts import HumanAct, RobotAct, Speaker, Utterance
from micobot.dialog.phrasing import templates
from micobot.interaction import HumanTurn, HumanView, Move
from micobot.sim import HumanProfile, Mood, OfflineHuman
from micobot.task import Task
from micobot.taskfile import load_task
from micobot.world import World

POUR = load_task("pour_package")
N = 2000


def view(
    task: Task,
    said: Utterance | None = None,
    *,
    next_step: int = 0,
    did: int | None = None,
    succeeded: bool | None = None,
    turn: int = 1,
) -> HumanView:
    n = len(task.steps)
    state = World(task).initial_state()
    return HumanView(
        task,
        state,
        next_step,
        tuple(None for _ in range(n)),
        frozenset(),
        said,
        did,
        succeeded,
        turn,
    )


def robot(act: RobotAct, human: tuple[int, ...], robot_steps: tuple[int, ...] = ()) -> Utterance:
    return Utterance(Speaker.ROBOT, act, "Could you please help me?", robot_steps, human)


def human(profile: HumanProfile, task: Task = POUR, seed: int = 0) -> OfflineHuman:
    h = OfflineHuman(profile)
    opening = h.reset(task, np.random.default_rng(seed))
    assert opening is not None
    assert opening.speaker is Speaker.HUMAN
    return h


def acceptance(h: OfflineHuman, said: Utterance, task: Task = POUR, n: int = N) -> float:
    accepted = 0
    for _ in range(n):
        turn = h.respond(view(task, said))
        assert turn.utterance is not None  # silence is 0
        if turn.utterance.act is HumanAct.ACCEPT:
            accepted += 1
            assert turn.commits == said.human_steps
            assert turn.utterance.human_steps == said.human_steps
        else:
            assert turn.utterance.act is HumanAct.REJECT
            assert turn.commits == ()
    return accepted / n


def close(rate: float, p: float, n: int = N) -> bool:
    p = min(1.0, p)
    if p in (0.0, 1.0):
        return rate == p
    return abs(rate - p) < 4 * math.sqrt(p * (1 - p) / n)


# -- acceptance ---------------------------------------------------------------------------


@pytest.mark.parametrize("mood", list(Mood))
@pytest.mark.parametrize("p", [0.0, 0.3, 0.7, 1.0])
def test_plain_requests_are_accepted_with_p_help(mood, p):
    h = human(HumanProfile(p_help=p, mood=mood))
    rate = acceptance(h, robot(RobotAct.ASK_FOR_HELP, (0,)))
    assert close(rate, p), (mood, p, rate)
    assert len(h.answers) == N
    assert {kind for kind, _ in h.answers} == {"plain"}


@pytest.mark.parametrize(("p", "bonus"), [(0.3, 0.25), (0.2, 0.5), (0.9, 0.25)])
def test_explaining_an_incapability_raises_acceptance_by_explain_bonus(p, bonus):
    profile = HumanProfile(p_help=p, explain_bonus=bonus, split_bonus=0.0)
    plain = acceptance(human(profile), robot(RobotAct.ASK_FOR_HELP, (3,)))
    h = human(profile)
    explained = acceptance(h, robot(RobotAct.EXPLAIN_INCAPABILITY, (3,)))
    assert close(plain, p), plain
    assert close(explained, p + bonus), (explained, p + bonus)
    assert {kind for kind, _ in h.answers} == {"explained"}
    # Once explained, a later plain request for the same step keeps the bonus ...
    assert close(acceptance(h, robot(RobotAct.ASK_FOR_HELP, (3,))), p + bonus)
    # ... but not one for another step.
    assert close(acceptance(h, robot(RobotAct.ASK_FOR_HELP, (0,))), p)


@pytest.mark.parametrize(("p", "bonus"), [(0.3, 0.25), (0.1, 0.6)])
def test_a_split_with_robot_steps_raises_acceptance_by_split_bonus(p, bonus):
    profile = HumanProfile(p_help=p, split_bonus=bonus, explain_bonus=0.05)
    h = human(profile)
    split = robot(RobotAct.PROPOSE_SPLIT, (3,), robot_steps=(2,))
    rate = acceptance(h, split)
    assert close(rate, p + bonus), (rate, p + bonus)
    assert {kind for kind, _ in h.answers} == {"split"}
    # A split that offers nothing and asks no less than before gets no bonus.
    h = human(profile)
    assert close(acceptance(h, robot(RobotAct.PROPOSE_SPLIT, (2, 3))), p)


@pytest.mark.parametrize(("bonuses", "expected"), [("add", 0.1 + 0.2 + 0.3), ("max", 0.1 + 0.3)])
def test_an_explained_split_gets_both_bonuses_or_the_larger(bonuses, expected):
    profile = HumanProfile(p_help=0.1, explain_bonus=0.2, split_bonus=0.3, bonuses=bonuses)
    h = human(profile)
    h.respond(view(POUR, robot(RobotAct.EXPLAIN_INCAPABILITY, (3,))))  # now explained
    rate = acceptance(h, robot(RobotAct.PROPOSE_SPLIT, (3,), robot_steps=(2,)))
    assert close(rate, expected), (bonuses, rate, expected)


def test_the_bonus_rule_is_add_or_max():
    with pytest.raises(ValueError, match="bonuses must be add or max"):
        HumanProfile(bonuses="sum")  # type: ignore[arg-type]  # a name from a flag


def test_a_split_asking_less_than_the_last_request_gets_the_bonus():
    profile = HumanProfile(p_help=0.3, split_bonus=0.4, explain_bonus=0.0)
    h = human(profile)
    bigger, smaller = robot(RobotAct.ASK_FOR_HELP, (2, 3)), robot(RobotAct.PROPOSE_SPLIT, (3,))
    accepted = 0
    for _ in range(N):
        h.respond(view(POUR, bigger, next_step=2))
        turn = h.respond(view(POUR, smaller, next_step=2))
        assert turn.utterance is not None
        accepted += turn.utterance.act is HumanAct.ACCEPT
    assert close(accepted / N, 0.7)


def test_requests_for_steps_already_done_get_no_answer():
    h = human(HumanProfile(p_help=1.0))
    turn = h.respond(view(POUR, robot(RobotAct.ASK_FOR_HELP, (0, 1)), next_step=2))
    assert turn == HumanTurn()
    turn = h.respond(view(POUR, robot(RobotAct.ASK_FOR_HELP, (1, 2)), next_step=2))
    assert turn.commits == (2,)


# -- silence and initiative ---------------------------------------------------------------


def test_silence_one_never_says_anything():
    h = human(HumanProfile(p_help=1.0, silence=1.0, initiative=1.0))
    views = [
        view(POUR, robot(RobotAct.ASK_FOR_HELP, (0,))),
        view(POUR, robot(RobotAct.EXPLAIN_INCAPABILITY, (3,)), next_step=3),
        view(POUR, robot(RobotAct.PROPOSE_SPLIT, (3,), (2,)), next_step=2),
        view(POUR, Utterance(Speaker.ROBOT, RobotAct.RESPOND, "Sure.", (0,), (), True)),
        view(POUR, did=0, succeeded=True),
        view(POUR, did=0, succeeded=False),
        view(POUR),
    ]
    for _ in range(100):
        for v in views:
            turn = h.respond(v)
            assert turn.utterance is None
            assert turn.commits == ()


def test_silence_zero_answers_every_request():
    h = human(HumanProfile(p_help=0.5, silence=0.0))
    for _ in range(200):
        assert h.respond(view(POUR, robot(RobotAct.ASK_FOR_HELP, (0,)))).utterance is not None


def vocabulary(task: Task) -> set[str]:
    words: set[str] = set()
    for name, aliases in [(o.name, o.aliases) for o in task.objects] + [
        (f.name, f.aliases) for f in task.furniture
    ]:
        words.add(name.replace("_", " "))
        words.update(a for a in aliases if a)
    for abstract in task.plan:
        words.add(abstract.name.lower())
        words.update(a.lower() for a in abstract.aliases if a)
    return {w.lower() for w in words}


def mentions(text: str, words: set[str]) -> bool:
    low = text.lower()
    return any(re.search(rf"\b{re.escape(w)}\b", low) for w in words)


@pytest.mark.parametrize("task_name", ["pour_package", "assemble_car", "pack_gift_box"])
@pytest.mark.parametrize("mood", list(Mood))
def test_initiative_one_volunteers_requests_and_proposes_splits(task_name, mood):
    task = load_task(task_name)
    words = vocabulary(task)
    h = human(HumanProfile(p_help=1.0, mood=mood, initiative=1.0), task)
    seen: dict[HumanAct | RobotAct, int] = {}
    for i in range(300):
        nxt = i % len(task.steps)
        turn = h.respond(view(task, next_step=nxt, did=None, turn=i + 1))
        u = turn.utterance
        assert u is not None
        assert u.speaker is Speaker.HUMAN
        assert u.act in (HumanAct.VOLUNTEER, HumanAct.REQUEST_ROBOT, HumanAct.PROPOSE_SPLIT)
        seen[u.act] = seen.get(u.act, 0) + 1
        assert u.text.strip()
        assert "{" not in u.text
        assert mentions(u.text, words), (u.act, u.text)
        rest = tuple(task.bundles[task.steps[nxt].abstract])
        rest = tuple(s for s in rest if s >= nxt)
        if u.act is HumanAct.VOLUNTEER:
            assert turn.commits == rest
            assert u.human_steps == rest
            assert u.robot_steps == ()
        elif u.act is HumanAct.REQUEST_ROBOT:
            assert turn.commits == ()
            assert u.robot_steps == (nxt,)
        else:
            assert len(rest) >= 2
            assert turn.commits == u.human_steps == rest[-1:]
            assert u.robot_steps == rest[:-1]
    assert set(seen) == {HumanAct.VOLUNTEER, HumanAct.REQUEST_ROBOT, HumanAct.PROPOSE_SPLIT}
    assert all(count >= 20 for count in seen.values()), seen


def test_initiative_zero_never_takes_the_initiative():
    h = human(HumanProfile(p_help=1.0, initiative=0.0))
    for i in range(300):
        turn = h.respond(view(POUR, next_step=i % 5, did=i % 5, succeeded=True))
        assert turn.commits == ()
        if turn.utterance is not None:
            assert turn.utterance.act is HumanAct.SMALLTALK


def test_a_failed_robot_step_is_reported():
    h = human(HumanProfile(p_help=1.0))
    turn = h.respond(view(POUR, did=2, succeeded=False, next_step=2))
    assert turn.utterance is not None
    assert turn.utterance.act is HumanAct.INFORM


# -- templates ----------------------------------------------------------------------------

HUMAN_SLOTS = {"task", "steps", "thing", "robot_part", "human_part"}  # what OfflineHuman fills
ROBOT_SLOTS = {  # what AskForHelpPolicy fills, per key
    "ask_for_human_help": {"steps"},
    "explain_incapability": {"steps"},
    "respond_accept": {"steps"},
    "respond_reject": {"steps"},
    "respond_thanks": set(),
    "propose_split": {"robot_part", "human_part"},
    "propose_split_you_first": {"robot_part", "human_part"},
    "propose_split_in_turn": {"turns"},
    "explain_incapability_why": {"steps", "reason"},
    "split_reason": {"steps", "reason"},
    "confirm": {"steps"},
    "answer": {"steps"},
}


def placeholders(text: str) -> set[str]:
    return {name for _, name, _, _ in string.Formatter().parse(text) if name is not None}


def test_every_human_act_has_five_phrasings_per_mood():
    lines = templates("human")
    acts = {k: v for k, v in lines.items() if k != "version"}
    assert {"accept", "reject", "volunteer", "request_robot", "propose_split"} <= set(acts)
    for act, moods in acts.items():
        assert set(moods) == {m.value for m in Mood}, act
        for mood, options in moods.items():
            assert len(options) >= 5, (act, mood)
            assert len(set(options)) == len(options), (act, mood)
            for option in options:
                assert isinstance(option, str)
                assert option.strip()
                assert placeholders(option) <= HUMAN_SLOTS, option


def test_every_robot_key_has_five_phrasings():
    lines = templates("robot")
    keys = {k: v for k, v in lines.items() if k != "version"}
    assert {a.value for a in RobotAct if a is not RobotAct.RESPOND} <= set(keys)
    spoken = [m.spec for m in Move if m.spec.template is not None]
    assert {
        k for spec in spoken for k in (spec.template, spec.template_without_robot_steps) if k
    } <= set(keys)
    assert {"respond_accept", "respond_reject", "respond_thanks"} <= set(keys)
    for key, options in keys.items():
        assert len(options) >= 5, key
        assert len(set(options)) == len(options), key
        for option in options:
            assert isinstance(option, str)
            assert option.strip()
            assert placeholders(option) <= ROBOT_SLOTS.get(key, set()), (key, option)


@pytest.mark.parametrize(
    ("task_name", "step", "aliases"),
    [
        ("pour_package", 2, {"shears"}),
        ("pack_gift_box", 1, {"parchment", "tissue"}),
    ],
)
def test_aliases_appear_in_the_humans_words(task_name, step, aliases):
    task = load_task(task_name)
    found: set[str] = set()
    for seed in range(300):
        h = human(HumanProfile(p_help=1.0, mood=list(Mood)[seed % 2]), task, seed)
        turn = h.respond(view(task, robot(RobotAct.ASK_FOR_HELP, (step,)), next_step=step))
        assert turn.utterance is not None
        low = turn.utterance.text.lower()
        found.update(a for a in aliases if re.search(rf"\b{a}\b", low))
    assert found == aliases


# -- the profile ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "field", ["p_help", "initiative", "silence", "explain_bonus", "split_bonus"]
)
@pytest.mark.parametrize("value", [-0.01, 1.01, 2.0, -1.0, float("nan")])
def test_profile_rejects_values_outside_the_unit_interval(field, value):
    with pytest.raises(ValueError, match=field):
        HumanProfile(**{field: value})


@pytest.mark.parametrize(
    "field", ["p_help", "initiative", "silence", "explain_bonus", "split_bonus"]
)
@pytest.mark.parametrize("value", [0.0, 0.5, 1.0])
def test_profile_accepts_the_unit_interval(field, value):
    assert getattr(HumanProfile(**{field: value}), field) == value
