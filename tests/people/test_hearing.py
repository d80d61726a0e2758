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
