"""The person's own reading of the robot's words (never the robot's parser)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from micobot.dialog.phrasing import TemplateGeneration
from micobot.interaction import Move
from micobot.people.hearing import Listener
from micobot.taskfile import load_task

PAPER_TASKS = ("pour_package", "assemble_car", "pack_gift_box")
POUR = load_task("pour_package")


@pytest.mark.parametrize("name", PAPER_TASKS)
@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_the_robots_clear_words_are_understood(name: str, data: st.DataObject):
    """Whatever the template and the names it picks, the person hears what the robot meant:
    the yardstick is fair to a robot that says what it means."""
    task = load_task(name)
    nxt = data.draw(st.integers(0, len(task.steps) - 1))
    bundle = task.bundles[task.steps[nxt].abstract]
    steps = data.draw(st.sampled_from([(nxt,), tuple(range(nxt, bundle.stop))]))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    gen, hear = TemplateGeneration(task), Listener(task)
    for move in (Move.ASK, Move.EXPLAIN):
        heard = hear.read(gen.line(move, (), steps, rng), nxt)
        assert heard.asked == tuple(sorted(steps))
        assert not heard.unclear
    explained = hear.read(gen.line(Move.EXPLAIN, (), steps, rng), nxt)
    assert explained.cannot == tuple(sorted(steps))
    accepted = hear.read(gen.line(Move.ACCEPT, steps, (), rng), nxt)
    assert accepted.offered == tuple(sorted(steps))
    assert accepted.asked == ()
    if len(steps) > 1:
        split = hear.read(gen.line(Move.PROPOSE_SPLIT, steps[:-1], steps[-1:], rng), nxt)
        assert (split.offered, split.asked) == (steps[:-1], steps[-1:])


def test_a_wrong_object_is_not_a_step_of_the_plan():
    hear = Listener(POUR)
    assert hear.read("Could you open the package with the scissors?", 2).asked == (3,)
    wrong = hear.read("Could you open the bowl with the scissors?", 2)
    assert wrong.asked == ()
    assert wrong.unclear
    elsewhere = hear.read("Could you bring the bowl to the couch?", 0)  # the table, in the plan
    assert elsewhere.unclear
    assert hear.read("Could you bring the bowl to the coffee table?", 0).asked == (0,)


def test_done_steps_are_not_asked_for():
    hear = Listener(POUR)
    assert hear.read("Could you bring the bowl to the coffee table?", 0).asked == (0,)
    assert hear.read("Could you bring the bowl to the coffee table?", 1).unclear


def test_a_request_without_steps_refers_to_the_steps_named_last():
    heard = Listener(POUR).read("I can't open the package with the shears. Could you do it?", 2)
    assert heard.cannot == (3,)
    assert heard.asked == (3,)
    assert not Listener(POUR).read("Thank you so much!", 2).asks
    assert Listener(POUR).read("Could you do it?", 2).unclear  # do what?


@pytest.mark.parametrize("name", PAPER_TASKS)
@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_a_remembered_reading_is_the_reading_made_afresh(name: str, data: st.DataObject):
    """The shared listener keeps its readings (issue 19): a line read again, at any next
    step, in any order, is heard exactly as a listener that keeps nothing hears it."""
    task = load_task(name)
    gen = TemplateGeneration(task)
    remembering, afresh = Listener(task, remember=8), Listener(task, remember=0)
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    lines = []
    for _ in range(6):
        nxt = data.draw(st.integers(0, len(task.steps) - 1))
        move = data.draw(st.sampled_from([Move.ASK, Move.EXPLAIN, Move.ACCEPT]))
        lines.append(
            gen.line(move, (), (nxt,), rng)
            if move is not Move.ACCEPT
            else gen.line(move, (nxt,), (), rng)
        )
    lines.append(data.draw(st.text(st.sampled_from("abcdefghijklmnopqrstuvwxyz ,.?'"))))
    for _ in range(30):  # more readings than it keeps: some are forgotten and made again
        text = data.draw(st.sampled_from(lines))
        nxt = data.draw(st.integers(0, len(task.steps)))
        assert remembering.read(text, nxt) == afresh.read(text, nxt)


def test_one_listener_per_task_content_in_a_process():
    from micobot.people.hearing import listener

    again = load_task("pour_package")  # another object, the same content
    assert listener(POUR) is listener(again)
    edited = POUR.model_copy(update={"title": POUR.title + " quickly"})
    assert listener(edited) is not listener(POUR)
    assert listener(load_task("assemble_car")).task.name == "assemble_car"


def test_the_opening_words_are_the_tasks_activity_once_per_content():
    from micobot.dialog.grammar import activity
    from micobot.sim.humans import task_activity

    for name in PAPER_TASKS:
        task = load_task(name)
        assert task_activity(task) == activity(task)
    edited = POUR.model_copy(update={"title": "Pour the rice into the bowl"})
    assert task_activity(edited) == activity(edited) != activity(POUR)
