"""Grammar from the task's data: plural names, articles, and every robot line checked."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from micobot.dialog import grammar
from micobot.dialog.phrasing import TemplateGeneration, templates
from micobot.interaction import Move
from micobot.taskfile import builtin_tasks, load_task


def test_plural_names_take_plural_verbs_and_the_task_file_can_say_otherwise():
    car = load_task("assemble_car")
    assert grammar.plural(car, "wheels")
    assert grammar.plural(car, "tyres")
    assert not grammar.plural(car, "drill")
    dinner = load_task("serve_dinner")
    assert grammar.plural(dinner, "napkins")
    assert not grammar.plural(dinner, "cutlery")  # the task file: plural: false
    assert not grammar.plural(dinner, "bag of chips")  # the head noun is the bag
    assert grammar.agree("The wheels is still where it was.", car) == (
        "The wheels are still where it was."
    )
    assert grammar.agree("the drill are here; the tyres has gone", car) == (
        "the drill is here; the tyres have gone"
    )
    assert grammar.agree("The cutlery are on the table.", dinner) == "The cutlery is on the table."


def test_the_task_title_becomes_a_phrase_with_articles():
    assert grammar.activity(load_task("pour_package")) == "pour the package into the bowl"
    assert grammar.activity(load_task("assemble_car")) == "assemble the toy car"
    for name in builtin_tasks():
        task = load_task(name)
        assert grammar.problems(grammar.activity(task), task) == []


def test_the_check_finds_each_kind_of_mistake():
    pour = load_task("pour_package")
    assert grammar.problems("The scissors is on the table.", pour)
    assert grammar.problems("I'd love some help to pour package into bowl.", pour)
    assert grammar.problems("You're taking care of open the package?", pour)
    assert grammar.problems("The scissors are on the table; I'll open the package.", pour) == []


def step_sets(task):
    """Every set of steps the robot may name: each step, each run inside an abstract step,
    each whole abstract step, and pairs of those across two abstract steps."""
    runs = []
    for bundle in task.bundles:
        steps = list(bundle)
        for i, j in itertools.combinations(range(len(steps) + 1), 2):
            runs.append(tuple(steps[i:j]))
    pairs = [a + b for a, b in itertools.combinations(runs, 2) if set(a).isdisjoint(b)]
    return runs + pairs[:60]


@pytest.mark.parametrize("name", builtin_tasks())
def test_every_robot_line_of_every_template_passes_the_grammar_check(name):
    """Every verbal move, its every template, about every set of steps it may name, with the
    task file's names and with each alias the person may have used (the robot takes up the
    person's name for a thing)."""
    task = load_task(name)
    generation = TemplateGeneration(task)
    aliases = [a for thing in task.objects for a in thing.aliases]
    aliases += [a for thing in task.furniture for a in thing.aliases]
    verbal = [m for m in Move if m.spec.act is not None]
    checked = 0
    for steps in step_sets(task):
        for move in verbal:
            for seed in range(len(templates("robot")["ask_for_human_help"])):
                rng = np.random.default_rng(seed)
                generation.reset()
                heard = [("human", f"the {aliases[seed % len(aliases)]}")] if seed % 2 else []
                if move is Move.PROPOSE_SPLIT and len(steps) > 1:
                    # the robot first, the person first, and taking turns
                    splits = [
                        (steps[:1], steps[1:]),
                        (steps[1:], steps[:1]),
                        (steps[1::2], steps[::2]),
                    ]
                else:
                    splits = [(steps, steps)]
                for robot, human in splits:
                    line = generation.line(move, robot, human, rng, dialog=heard)
                    assert grammar.problems(line, task) == [], line
                    checked += 1
    assert checked > 200


def test_a_split_is_said_in_the_plans_order():
    """pack_gift_box's lid (4) and wrap (6) for the person, the ribbons (5) for the robot:
    the line says them 4, 5, 6, whoever does each."""
    task = load_task("pack_gift_box")
    generation = TemplateGeneration(task)
    for seed in range(5):
        line = generation.line(Move.PROPOSE_SPLIT, (4,), (3, 5), np.random.default_rng(seed))
        line = line.split(". ", 1)[1]  # after the sentence that says why (both have a why)
        lid, ribbons, wrap = (line.index(w) for w in ("lid", "bring the ribbons", "wrap"))
        assert lid < ribbons < wrap, line
        line = generation.line(Move.PROPOSE_SPLIT, (5,), (3,), np.random.default_rng(seed))
        line = line.split(". ", 1)[1]
        assert line.index("lid") < line.index("wrap"), line  # the person's step comes first


def test_a_split_says_why_the_robot_leaves_the_persons_part_to_them():
    """The person's step has a ``why`` in the task file: the split gives it first; a split
    whose person's part has none says nothing of the sort."""
    task = load_task("assemble_car")
    generation = TemplateGeneration(task)
    why = task.steps[3].robot.why
    assert why
    for seed in range(8):
        line = generation.line(Move.PROPOSE_SPLIT, (2,), (3,), np.random.default_rng(seed))
        assert why in line, line
        assert line.index(why) < line.index("bring the drill"), line
        assert grammar.problems(line, task) == [], line
    plain = generation.line(Move.PROPOSE_SPLIT, (0,), (1,), np.random.default_rng(0))
    assert "because" not in plain
    assert ":" not in plain
