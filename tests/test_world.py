"""The forward model: states, primitives, preconditions, routes and travel; the skill library."""

from __future__ import annotations

import dataclasses
import itertools
import math

import pytest

from micobot.agent import Agent
from micobot.errors import PreconditionError, TaskFileError
from micobot.skills import (
    DEFAULT_SKILLS,
    Colocated,
    FlagIs,
    Move,
    Param,
    ParamKind,
    SetFlag,
    Skill,
    SkillLibrary,
)
from micobot.task import Primitive, Task
from micobot.taskfile import builtin_tasks, load_task, parse_task
from micobot.world import World, WorldState, shared_world

R, H = Agent.ROBOT, Agent.HUMAN

# pour_package's coordinates, copied by hand from src/micobot/tasks/pour_package.yaml
KITCHEN_COUNTER = (1.0, 4.4)
COFFEE_TABLE = (7.0, 2.5)
COUCH = (7.0, 3.8)
ROBOT_START = (7.0, 1.2)
# and pack_gift_box's console table
CONSOLE_TABLE = (9.4, 0.4)


def prim(text: str) -> Primitive:
    return Primitive.model_validate(text)


@pytest.fixture(params=builtin_tasks())
def task(request: pytest.FixtureRequest) -> Task:
    loaded = load_task(request.param)
    assert isinstance(loaded, Task)
    return loaded


# -- the plans ---------------------------------------------------------------------------


def test_each_plan_runs_and_achieves_each_step(task: Task) -> None:
    world = World(task)
    state = world.initial_state()
    for step in task.steps:
        assert world.unmet(state, step.primitive) == []
        assert not world.achieved(state, step.primitive), step.primitive
        state = world.apply(state, step.primitive, step=step)
        assert world.achieved(state, step.primitive), step.primitive


def test_rollout_returns_the_state_before_each_step(task: Task) -> None:
    world = World(task)
    before = world.rollout(world.initial_state(), task.steps)
    assert len(before) == len(task.steps)
    assert before[0] == world.initial_state()
    for i, step in enumerate(task.steps[:-1]):
        assert world.apply(before[i], step.primitive) == before[i + 1]


def test_pour_package_end_state() -> None:
    task = load_task("pour_package")
    world = World(task)
    state = world.initial_state()
    assert dict(state.locations) == {
        "bowl": "kitchen_counter",
        "package": "kitchen_counter",
        "scissors": "kitchen_counter",
    }
    assert state.flags == frozenset()
    assert (state.robot, state.human) == ("robot_start", "couch")
    for step in task.steps:
        state = world.apply(state, step.primitive)
    assert dict(state.locations) == {
        "bowl": "coffee_table",
        "package": "coffee_table",
        "scissors": "coffee_table",
    }
    assert state.flags == {("package", "open"), ("package", "empty"), ("bowl", "filled")}
    assert (state.robot, state.human) == ("robot_start", "couch")  # no agent was given


def test_apply_leaves_its_input_unchanged() -> None:
    task = load_task("pour_package")
    world = World(task)
    start = world.initial_state()
    snapshot = (dict(start.locations), start.flags, start.robot, start.human)
    after = world.apply(start, task.steps[0].primitive, R)
    assert after != start
    assert (dict(start.locations), start.flags, start.robot, start.human) == snapshot
    assert start.locations["bowl"] == "kitchen_counter"
    assert after.locations["bowl"] == "coffee_table"


# -- agent independence ------------------------------------------------------------------


def test_who_performs_a_step_changes_only_where_they_stand(task: Task) -> None:
    world = World(task)
    state = world.initial_state()
    moved = 0
    for step in task.steps:
        end = world.end_site(state, step.primitive)
        by_robot = world.apply(state, step.primitive, R)
        by_human = world.apply(state, step.primitive, H)
        by_nobody = world.apply(state, step.primitive)
        for result in (by_robot, by_human):
            assert dict(result.locations) == dict(by_nobody.locations)
            assert result.flags == by_nobody.flags
        assert (by_robot.robot, by_robot.human) == (end, state.human)
        assert (by_human.robot, by_human.human) == (state.robot, end)
        assert (by_nobody.robot, by_nobody.human) == (state.robot, state.human)
        moved += end != state.robot
        state = by_nobody
    assert moved  # the check above is not vacuous: steps do move the performer


def test_end_site_is_the_last_place_of_the_route() -> None:
    task = load_task("assemble_car")
    world = World(task)
    before = world.rollout(world.initial_state(), task.steps)
    ends = [world.end_site(s, step.primitive) for s, step in zip(before, task.steps, strict=True)]
    # pickplace ends at dest; put_on at the base (the car); switch at the tool (the drill),
    # which is on the coffee table by then
    assert ends == ["coffee_table"] * 8
    assert world.route(before[0], task.steps[0].primitive) == ("shelf", "coffee_table")
    assert world.route(before[4], task.steps[4].primitive) == ("console_table", "coffee_table")


# -- preconditions -----------------------------------------------------------------------


def test_opening_the_package_twice_is_refused() -> None:
    task = load_task("pour_package")
    world = World(task)
    state = world.initial_state()
    for step in task.steps[:4]:
        state = world.apply(state, step.primitive)
    step4 = task.steps[3]
    assert state.flag("package", "open")
    assert world.unmet(state, step4.primitive) == ["package must not be open"]
    with pytest.raises(PreconditionError) as exc:
        world.apply(state, step4.primitive, R, step=step4)
    assert exc.value.step == 4
    assert exc.value.primitive == "pick_open_place(scissors, package, coffee_table)"
    assert exc.value.unmet == ("package must not be open",)
    assert str(exc.value) == (
        "step 4 pick_open_place(scissors, package, coffee_table): package must not be open"
    )


def test_folding_the_flap_twice_is_refused() -> None:
    task = load_task("pack_gift_box")
    world = World(task)
    fold = task.steps[0].primitive
    assert str(fold) == "fold(box_flap)"
    folded = world.apply(world.initial_state(), fold)
    assert folded.flag("box_flap", "folded")
    with pytest.raises(PreconditionError) as exc:
        world.apply(folded, fold)
    assert exc.value.step is None
    assert str(exc.value) == "fold(box_flap): box flap must not be folded"


def test_a_tool_must_be_where_it_is_used() -> None:
    task = load_task("pour_package")
    world = World(task)
    state = world.initial_state()
    for step in task.steps[:2]:  # bowl and package to the coffee table, scissors stay behind
        state = world.apply(state, step.primitive)
    with pytest.raises(PreconditionError) as exc:
        world.apply(state, task.steps[3].primitive, H, step=task.steps[3])
    assert exc.value.unmet == (
        "scissors must be at the same place as package "
        "(scissors is at kitchen counter, package at coffee table)",
    )
    assert str(exc.value).startswith("step 4 pick_open_place(scissors, package, coffee_table): ")


def test_every_unmet_condition_is_listed_in_order() -> None:
    task = load_task("pour_package")
    world = World(task)
    state = world.initial_state()
    for step in task.steps[:4]:
        state = world.apply(state, step.primitive)
    state = world.apply(state, prim("pickplace(scissors, kitchen_counter)"))
    assert world.unmet(state, task.steps[3].primitive) == [
        "scissors must be at the same place as package "
        "(scissors is at kitchen counter, package at coffee table)",
        "package must not be open",
    ]


@pytest.mark.parametrize(
    ("text", "unmet"),
    [
        ("pickplace(bowl, bowl)", "obj and dest must differ (both are bowl)"),
        ("fold(bowl)", "bowl has no state 'folded'"),
        ("turn_on(couch)", "couch has no state 'on'"),
    ],
)
def test_conditions_in_words(text: str, unmet: str) -> None:
    world = World(load_task("pour_package"))
    messages = world.unmet(world.initial_state(), prim(text))
    assert len(messages) == 1
    assert messages[0].startswith(unmet)


def test_nothing_can_be_put_under_itself() -> None:
    task = load_task("pack_gift_box")
    world = World(task)
    state = world.initial_state()  # the flap rests on the box
    assert world.unmet(state, prim("pickplace(box, box_flap)")) == [
        "box flap rests on box, so box cannot go onto it"
    ]
    assert world.unmet(state, prim("pickplace(box_flap, couch)")) == []


def test_rollout_names_the_failing_step() -> None:
    task = load_task("pour_package")
    world = World(task)
    reordered = [task.steps[i] for i in (0, 1, 3, 2, 4)]
    with pytest.raises(PreconditionError) as exc:
        world.rollout(world.initial_state(), reordered)
    assert exc.value.step == 4
    assert "scissors must be at the same place as package" in str(exc.value)


# -- the state value ---------------------------------------------------------------------


def test_equal_states_hash_equal() -> None:
    task = load_task("pour_package")
    a = World(task).initial_state()
    b = World(task).initial_state()
    assert a is not b
    assert a == b
    assert hash(a) == hash(b)
    shuffled = WorldState(dict(reversed(list(a.locations.items()))), a.flags, a.robot, a.human)
    assert list(shuffled.locations) != list(a.locations)
    assert shuffled == a
    assert hash(shuffled) == hash(a)
    assert len({a, b, shuffled}) == 1


def test_states_that_differ_are_unequal() -> None:
    task = load_task("pour_package")
    world = World(task)
    a = world.initial_state()
    states = [
        a,
        world.apply(a, task.steps[0].primitive),
        WorldState(a.locations, a.flags | {("package", "open")}, a.robot, a.human),
        a.with_agent(R, "couch"),
        a.with_agent(H, "coffee_table"),
    ]
    assert len(set(states)) == len(states)
    assert all(x != y for x, y in itertools.combinations(states, 2))
    assert a != (a.locations, a.flags, a.robot, a.human)


def test_with_agent_returns_a_new_state() -> None:
    world = World(load_task("pour_package"))
    old = world.initial_state()
    robot_moved = old.with_agent(R, "kitchen_counter")
    human_moved = old.with_agent(H, "coffee_table")
    assert (old.robot, old.human) == ("robot_start", "couch")
    assert (robot_moved.robot, robot_moved.human) == ("kitchen_counter", "couch")
    assert (human_moved.robot, human_moved.human) == ("robot_start", "coffee_table")
    assert robot_moved.at(R) == "kitchen_counter"
    assert human_moved.at(H) == "coffee_table"
    for new in (robot_moved, human_moved):
        assert new is not old
        assert dict(new.locations) == dict(old.locations)
        assert new.flags == old.flags
    assert old == world.initial_state()


def test_states_are_frozen() -> None:
    state = World(load_task("pour_package")).initial_state()
    with pytest.raises(dataclasses.FrozenInstanceError):
        state.robot = "couch"  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        state.flags = frozenset()  # type: ignore[misc]
    assert state.robot == "robot_start"


def test_a_state_does_not_share_the_mapping_it_was_built_from() -> None:
    locations = {"bowl": "kitchen_counter"}
    state = WorldState(locations, frozenset(), "robot_start", "couch")
    before = hash(state)
    locations["bowl"] = "couch"
    assert state.locations["bowl"] == "kitchen_counter"
    assert state == WorldState({"bowl": "kitchen_counter"}, frozenset(), "robot_start", "couch")
    assert hash(state) == before


# -- geometry ----------------------------------------------------------------------------


def test_distances_are_straight_lines_between_yaml_coordinates() -> None:
    world = World(load_task("pour_package"))
    where = {
        "kitchen_counter": KITCHEN_COUNTER,
        "coffee_table": COFFEE_TABLE,
        "couch": COUCH,
        "robot_start": ROBOT_START,
    }
    assert set(world.sites) == set(where)
    for a, b in itertools.product(where, repeat=2):
        assert world.distance(a, b) == pytest.approx(math.dist(where[a], where[b]))


def test_travel_is_the_walk_to_the_route_and_along_it() -> None:
    task = load_task("pour_package")
    world = World(task)
    state = world.initial_state()
    bowl_to_table = prim("pickplace(bowl, coffee_table)")
    along = math.dist(KITCHEN_COUNTER, COFFEE_TABLE)
    travel = world.travel(state, bowl_to_table, ["couch", "robot_start", "kitchen_counter"])
    assert travel.shape == (3,)
    assert travel.tolist() == pytest.approx(
        [
            math.dist(COUCH, KITCHEN_COUNTER) + along,
            math.dist(ROBOT_START, KITCHEN_COUNTER) + along,
            along,
        ]
    )
    # once the bowl is on the coffee table, bringing it back starts there
    state = world.apply(state, bowl_to_table)
    back = prim("pickplace(bowl, kitchen_counter)")
    assert world.route(state, back) == ("coffee_table", "kitchen_counter")
    assert world.travel(state, back, ["couch"]).tolist() == pytest.approx(
        [math.dist(COUCH, COFFEE_TABLE) + along]
    )


def test_travel_follows_objects_resting_on_objects() -> None:
    task = load_task("pack_gift_box")
    world = World(task)
    before = world.rollout(world.initial_state(), task.steps)
    ribbons = task.steps[4]
    assert str(ribbons.primitive) == "pickplace(ribbons, coffee_table)"
    assert world.travel(before[4], ribbons.primitive, ["couch"]).tolist() == pytest.approx(
        [math.dist(COUCH, CONSOLE_TABLE) + math.dist(CONSOLE_TABLE, COFFEE_TABLE)]
    )
    # the bow goes on the lid, which is on the box, which is on the coffee table
    bow = task.steps[7]
    assert str(bow.primitive) == "pickplace(gift_bow, box_lid)"
    assert before[7].locations["box_lid"] == "box"
    assert world.site_of(before[7], "box_lid") == "coffee_table"
    assert world.route(before[7], bow.primitive) == ("coffee_table", "coffee_table")
    assert world.travel(before[7], bow.primitive, ["couch", "coffee_table"]).tolist() == (
        pytest.approx([math.dist(COUCH, COFFEE_TABLE), 0.0])
    )


# -- the skill library -------------------------------------------------------------------


def test_every_default_skill_is_well_formed() -> None:
    assert len(DEFAULT_SKILLS) == 12
    for name, skill in DEFAULT_SKILLS.items():
        assert skill.name == name
        params = [p.name for p in skill.params]
        assert len(set(params)) == len(params)
        assert skill.route
        assert set(skill.route) <= set(params), name
        for condition in skill.requires:
            named = {v for k, v in vars(condition).items() if k in ("a", "b", "obj", "place")}
            if isinstance(condition, FlagIs):
                named.add(condition.param)
            assert named <= set(params), (name, condition)
        for effect in skill.effects:
            named = {effect.obj, effect.dest} if isinstance(effect, Move) else {effect.param}
            assert named <= set(params), (name, effect)
        args = tuple(f"thing_{i}" for i in range(len(params)))
        words = skill.describe(args)
        assert "{" not in words
        assert "thing 0" in words, (name, words)
        assert skill.signature == f"{name}({', '.join(params)})"


def test_skills_reject_undeclared_parameters() -> None:
    obj = (Param("obj", ParamKind.OBJECT),)
    with pytest.raises(ValueError, match="unknown parameters"):
        Skill("bad", obj, (), (), ("dest",), "x")
    with pytest.raises(ValueError, match="unknown parameters"):
        Skill("bad", obj, (Colocated("obj", "tool"),), (), ("obj",), "x")
    with pytest.raises(ValueError, match="route"):
        Skill("bad", obj, (), (), (), "x")
    with pytest.raises(ValueError, match="share a name"):
        SkillLibrary((DEFAULT_SKILLS["fold"], DEFAULT_SKILLS["fold"]))


WATER = Skill(
    "water",
    (Param("plant", ParamKind.OBJECT), Param("can", ParamKind.OBJECT)),
    requires=(Colocated("can", "plant"), FlagIs("plant", "watered", value=False)),
    effects=(SetFlag("plant", "watered"),),
    route=("can", "plant"),
    phrase="water the {plant} with the {can}",
)

GARDEN = """\
name: water_the_plant
title: Water the plant
alpha: 10.0
timeout_s: 60.0
rooms:
  - {name: room, corner: [0.0, 0.0], size: [5.0, 5.0]}
furniture:
  - {name: sill, room: room, position: [1.0, 1.0]}
  - {name: sink, room: room, position: [4.0, 1.0]}
objects:
  - {name: plant, on: sill}
  - {name: can, on: sink}
human: {start: sink}
robot: {start: [2.5, 2.5]}
plan:
  - name: Water the plant
    steps:
      - do: pickplace(can, sill)
        human_s: 3.0
        robot: {success: 0.9, duration_s: 20.0}
      - do: water(plant, can)
        human_s: 5.0
        robot: {success: 0.5, duration_s: 30.0}
"""


def test_with_skill_adds_without_changing_the_defaults() -> None:
    before = dict(DEFAULT_SKILLS)
    library = DEFAULT_SKILLS.with_skill(WATER)
    assert "water" in library
    assert library["water"] is WATER
    assert len(library) == len(DEFAULT_SKILLS) + 1
    assert all(library[name] is skill for name, skill in before.items())
    assert "water" not in DEFAULT_SKILLS
    assert dict(DEFAULT_SKILLS) == before


def test_with_skill_replaces_a_skill_of_the_same_name() -> None:
    gentle = dataclasses.replace(DEFAULT_SKILLS["fold"], phrase="gently fold the {obj}")
    library = DEFAULT_SKILLS.with_skill(gentle)
    assert len(library) == len(DEFAULT_SKILLS)
    assert library["fold"].describe(("box_flap",)) == "gently fold the box flap"
    assert DEFAULT_SKILLS["fold"].describe(("box_flap",)) == "fold the box flap"


def test_a_custom_skill_needs_its_library() -> None:
    library = DEFAULT_SKILLS.with_skill(WATER)
    task = parse_task(GARDEN, "garden.yaml", library)
    assert [str(s.primitive) for s in task.steps] == ["pickplace(can, sill)", "water(plant, can)"]
    world = World(task, library)
    state = world.initial_state()
    water = task.steps[1].primitive
    assert world.unmet(state, water) == [
        "can must be at the same place as plant (can is at sink, plant at sill)"
    ]
    for step in task.steps:
        state = world.apply(state, step.primitive, H)
    assert state.flag("plant", "watered")
    assert world.achieved(state, water)
    assert state.human == "sill"

    with pytest.raises(TaskFileError) as exc:
        parse_task(GARDEN, "garden.yaml")
    (problem,) = exc.value.problems
    assert problem.field == "plan[0].steps[1].do"
    assert problem.line == GARDEN.splitlines().index("      - do: water(plant, can)") + 1
    assert problem.message == "unknown skill 'water'"
    assert str(exc.value).startswith(f"garden.yaml:{problem.line}: plan[0].steps[1].do: ")


@pytest.mark.parametrize("name", builtin_tasks())
def test_a_shared_world_is_one_per_task_content_and_a_fresh_worlds_equal(name: str) -> None:
    task = load_task(name)
    shared = shared_world(task)
    assert shared_world(load_task(name)) is shared  # another object of the same content
    edited = task.model_copy(update={"alpha": task.alpha / 2})
    assert shared_world(edited) is not shared
    assert shared_world(edited).task is edited
    fresh = World(task)
    state = shared.initial_state()
    assert state == fresh.initial_state()
    assert shared.sites == fresh.sites
    assert shared.coordinates == fresh.coordinates
    assert shared.rollout(state, task.steps) == fresh.rollout(state, task.steps)
    for step in task.steps:
        assert shared.travel(state, step.primitive, shared.sites).tolist() == (
            fresh.travel(state, step.primitive, fresh.sites).tolist()
        )
