"""One name per thing per episode, reasons from the task file, and the metrics that
watch the robot's words (repeats, name switches)."""

from __future__ import annotations

import numpy as np

from micobot.dialog.phrasing import Naming, TemplateGeneration
from micobot.interaction import Move, RobotAction
from micobot.sim import Collaboration, HumanProfile, OfflineHuman, layout_task
from micobot.taskfile import load_task

CAR = load_task("assemble_car")
POUR = load_task("pour_package")


def test_the_robot_names_each_thing_one_way_in_an_episode():
    gen = TemplateGeneration(CAR)
    naming = Naming(CAR)
    seen: dict[str, set[str]] = {}
    for seed in range(40):  # every template, every draw: the drill stays "the drill"
        line = gen.line(Move.ASK, (), (2,), np.random.default_rng(seed))
        for thing, words in naming.mentions(line):
            seen.setdefault(thing, set()).add(words)
    assert seen["drill"] == {"drill"}


def test_the_robot_takes_up_the_name_the_person_used():
    gen = TemplateGeneration(CAR)
    dialog = [("human", "Where's the screwdriver?")]
    line = gen.line(Move.ASK, (), (2,), np.random.default_rng(0), dialog=dialog)
    assert "screwdriver" in line
    gen.reset()
    fresh = gen.line(Move.ASK, (), (2,), np.random.default_rng(0))
    assert "screwdriver" not in fresh
    assert "drill" in fresh


def test_an_explanation_gives_the_task_files_reason():
    gen = TemplateGeneration(POUR)
    why = POUR.steps[3].robot.why
    assert why
    for seed in range(10):
        assert why in gen.line(Move.EXPLAIN, (), (3,), np.random.default_rng(seed))
    # a step with no reason in the file is explained without one
    assert POUR.steps[2].robot.why is None
    plain = gen.line(Move.EXPLAIN, (), (2,), np.random.default_rng(0))
    assert why not in plain


def test_repeated_requests_and_name_switches_are_counted():
    sim = Collaboration(POUR, layout_task(POUR), OfflineHuman(HumanProfile(p_help=0.0)))
    sim.reset(0)
    ask = RobotAction.say(
        Move.ASK, "Could you bring the bowl to the coffee table?", human_steps=(0,)
    )
    for _ in range(3):
        if sim.finished:
            break
        sim.step(ask)
    renamed = RobotAction.say(Move.ASK, "Could you bring the dish to the table?", human_steps=(1,))
    if not sim.finished:
        sim.step(renamed)
    summary = sim.summary()
    assert summary["repeat_requests"] == 2
    assert summary["most_repeats_in_a_row"] == 2
    assert summary["name_switches"] == 2  # "the dish" and "the table", unasked
