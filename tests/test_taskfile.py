"""Task files: the built-in tasks, loading by name or path, and every way a file can be wrong."""

from __future__ import annotations

import copy
import pickle
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from micobot.errors import TaskFileError, UnknownTaskError
from micobot.skills import DEFAULT_SKILLS, Param, ParamKind, SetFlag, Skill
from micobot.task import Task
from micobot.taskfile import builtin_task_text, builtin_tasks, load_task, parse_task
from micobot.world import World

BUILTINS = ("assemble_car", "pack_gift_box", "pour_package", "serve_dinner")


class _Yaml12Loader(yaml.SafeLoader):
    """YAML 1.2 booleans, as task files are read: the key ``on`` stays the word ``on``."""


_Yaml12Loader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Yaml12Loader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)


def parsed(name: str) -> dict[str, Any]:
    """The parsed YAML of a built-in task, read the way the project reads task files."""
    data = yaml.load(builtin_task_text(name), Loader=_Yaml12Loader)
    assert isinstance(data, dict)
    assert data["objects"][0]["on"]  # `on` was read as a key, not as True
    return data


def dump(data: Any) -> str:
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None, allow_unicode=True)


# -- the built-in tasks ------------------------------------------------------------------


def test_builtin_task_names() -> None:
    assert builtin_tasks() == BUILTINS


@pytest.mark.parametrize("name", BUILTINS)
def test_every_builtin_task_loads(name: str) -> None:
    task = load_task(name)
    assert isinstance(task, Task)
    assert task.name == name
    assert len(task.steps) == sum(len(a.steps) for a in task.plan)
    assert [s.index for s in task.steps] == list(range(len(task.steps)))
    # the bundles partition the steps in order
    assert [i for r in task.bundles for i in r] == list(range(len(task.steps)))
    assert all(task.steps[i].abstract == a for a, r in enumerate(task.bundles) for i in r)
    # the plan runs from the initial state
    world = World(task)
    assert len(world.rollout(world.initial_state(), task.steps)) == len(task.steps)


@pytest.mark.parametrize(
    ("name", "low", "abstract", "infeasible", "weak"),
    [
        ("pour_package", 5, 3, {4}, set()),
        ("assemble_car", 8, 4, {4, 6, 7, 8}, {5}),
        ("pack_gift_box", 8, 4, {4, 6, 7}, {2, 5}),
    ],
)
def test_paper_tasks_match_appendix_a(
    name: str, low: int, abstract: int, infeasible: set[int], weak: set[int]
) -> None:
    task = load_task(name)
    assert len(task.steps) == low
    assert len(task.plan) == abstract
    assert {s.number for s in task.steps if s.robot.success == 0} == infeasible
    assert {s.number for s in task.steps if 0 < s.robot.success < 0.5} == weak


def test_serve_dinner_is_long_and_mixed() -> None:
    task = load_task("serve_dinner")
    assert len(task.steps) >= 30
    assert len(task.plan) >= 8
    success = [s.robot.success for s in task.steps]
    assert any(p >= 0.8 for p in success)
    assert any(0 < p < 0.5 for p in success)
    assert any(p == 0 for p in success)


def test_parchment_is_an_alias_of_the_tissue_paper() -> None:
    task = load_task("pack_gift_box")
    paper = task.object_named("gift_tissue_paper")
    assert paper is not None
    assert "parchment" in paper.aliases
    assert all("parchment" not in o.aliases for o in task.objects if o is not paper)


@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_tasks_survive_pickle(name: str) -> None:
    task = load_task(name)
    assert task.steps  # fill the cached properties before pickling
    copy_ = pickle.loads(pickle.dumps(task))
    assert copy_ == task
    assert copy_ is not task
    assert copy_.steps == task.steps
    assert copy_.bundles == task.bundles
    world = World(copy_)
    assert world.rollout(world.initial_state(), copy_.steps)


def test_world_state_survives_pickle() -> None:
    task = load_task("pour_package")
    world = World(task)
    state = world.apply(world.initial_state(), task.steps[0].primitive)
    copy_ = pickle.loads(pickle.dumps(state))
    assert copy_ == state
    assert hash(copy_) == hash(state)
    assert dict(copy_.locations) == dict(state.locations)
    assert copy_.flags == state.flags
    assert (copy_.robot, copy_.human) == (state.robot, state.human)


# -- load_task ---------------------------------------------------------------------------


def test_load_task_reads_a_file_by_path(tmp_path: Path) -> None:
    text = builtin_task_text("pour_package").replace("name: pour_package", "name: my_pour")
    file = tmp_path / "my_pour.yaml"
    file.write_text(text, encoding="utf-8")
    for spec in (file, str(file)):
        task = load_task(spec)
        assert task.name == "my_pour"
        assert task.steps == load_task("pour_package").steps


def test_unknown_task_name_lists_the_builtins() -> None:
    with pytest.raises(UnknownTaskError) as exc:
        load_task("pour_pakage")
    message = str(exc.value)
    assert "'pour_pakage'" in message
    assert "did you mean 'pour_package'?" in message
    assert all(name in message for name in BUILTINS)


def test_missing_file_is_an_unknown_task(tmp_path: Path) -> None:
    with pytest.raises(UnknownTaskError, match=r"no task file at .*nowhere\.yaml: check the path"):
        load_task(tmp_path / "nowhere.yaml")
    with pytest.raises(UnknownTaskError):
        builtin_task_text("nowhere")


def test_unreadable_file_is_a_task_file_error(tmp_path: Path) -> None:
    file = tmp_path / "latin1.yaml"
    file.write_bytes("name: caf\xe9\n".encode("latin-1"))
    with pytest.raises(TaskFileError) as exc:
        load_task(file)
    assert str(exc.value).startswith(f"{file}: cannot read the file")
    assert "Fix: give a readable UTF-8 file" in str(exc.value)


_POKE = Skill(
    "poke",
    (Param("obj", ParamKind.OBJECT),),
    requires=(),
    effects=(SetFlag("obj", "poked"),),
    route=("obj",),
    phrase="poke the {obj}",
)


def test_load_builtin_by_name_with_an_extended_skill_library() -> None:
    # A library that extends the defaults still knows every skill the built-ins use.
    task = load_task("pour_package", DEFAULT_SKILLS.with_skill(_POKE))
    assert task == load_task("pour_package")


# -- malformed task files ----------------------------------------------------------------


def _swap(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times"
    return text.replace(old, new)


def _text(old: str, new: str) -> Callable[[], str]:
    """A builtin pour_package file with one piece of text replaced."""
    return lambda: _swap(builtin_task_text("pour_package"), old, new)


def _data(mutate: Callable[[dict[str, Any]], object]) -> Callable[[], str]:
    """The parsed pour_package file, mutated in place, dumped back to YAML."""

    def make() -> str:
        data = parsed("pour_package")
        mutate(data)
        return dump(data)

    return make


def _reverse_opening_steps(data: dict[str, Any]) -> None:
    # pick_open_place(scissors, package, ...) before pickplace(scissors, coffee_table)
    data["plan"][1]["steps"].reverse()


def _open_twice(data: dict[str, Any]) -> None:
    steps = data["plan"][1]["steps"]
    steps.append(copy.deepcopy(steps[1]))


@dataclass(frozen=True)
class Bad:
    """A malformed file with exactly one fault, and what the error must say about it.

    ``line`` is either a line number or text found on the offending line (with the
    occurrence to take, 1-based).
    """

    id: str
    make: Callable[[], str]
    field: str
    line: int | str | tuple[str, int]
    says: tuple[str, ...]


BAD_FILES = [
    Bad(
        "yaml_syntax",
        _text("alpha: 10.0\n", "alpha: 10.0: x\n"),
        "",
        "alpha: 10.0: x",
        ("invalid YAML: mapping values are not allowed here", "Fix: fix the YAML syntax"),
    ),
    Bad(
        "missing_plan",
        _data(lambda d: d.pop("plan")),
        "plan",
        1,
        ("a required field is missing", "Fix: add `plan:`"),
    ),
    Bad(
        "missing_alpha",
        _data(lambda d: d.pop("alpha")),
        "alpha",
        1,
        ("a required field is missing", "Fix: add `alpha:`"),
    ),
    Bad(
        "missing_object_on",
        _text("{name: bowl, on: kitchen_counter, ", "{name: bowl, "),
        "objects[0].on",
        "{name: bowl, aliases",
        ("a required field is missing", "Fix: add `on:`"),
    ),
    Bad(
        "missing_step_robot",
        _data(lambda d: d["plan"][0]["steps"][1].pop("robot")),
        "plan[0].steps[1].robot",
        "pickplace(package, coffee_table)",
        ("a required field is missing", "Fix: add `robot:`"),
    ),
    Bad(
        "unknown_skill",
        _text("do: pickplace(bowl, ", "do: pickplce(bowl, "),
        "plan[0].steps[0].do",
        "pickplce(",
        ("unknown skill 'pickplce'", "Fix: did you mean 'pickplace'?"),
    ),
    Bad(
        "object_on_unknown_furniture",
        _text("{name: bowl, on: kitchen_counter", "{name: bowl, on: dining_table"),
        "objects[0].on",
        "on: dining_table",
        ("'dining_table' is not a furniture or object", "use one of:", "coffee_table"),
    ),
    Bad(
        "step_names_unknown_object",
        _text("do: pickplace(bowl, ", "do: pickplace(bowel, "),
        "plan[0].steps[0].do",
        "pickplace(bowel,",
        ("'bowel' (obj of pickplace) is not an object", "Fix: did you mean 'bowl'?"),
    ),
    Bad(
        "step_moves_furniture",
        _text("do: pickplace(bowl, ", "do: pickplace(couch, "),
        "plan[0].steps[0].do",
        "pickplace(couch,",
        ("'couch' (obj of pickplace) is not an object", "use one of: bowl, package, scissors"),
    ),
    Bad(
        "empty_plan",
        _data(lambda d: d.update(plan=[])),
        "plan",
        "plan: []",
        ("at least 1 item", "Fix: give at least 1 item"),
    ),
    Bad(
        "empty_abstract_step",
        _data(lambda d: d["plan"][1].update(steps=[])),
        "plan[1].steps",
        "steps: []",
        ("at least 1 item", "Fix: give at least 1 item"),
    ),
    Bad(
        "objects_rest_on_each_other",
        lambda: _swap(
            _swap(
                builtin_task_text("pour_package"),
                "{name: bowl, on: kitchen_counter",
                "{name: bowl, on: package",
            ),
            "{name: package, on: kitchen_counter",
            "{name: package, on: bowl",
        ),
        "objects[0].on",
        "{name: bowl, on: package",
        ("cycle (bowl on package on bowl)", "Fix: make one of them rest on furniture"),
    ),
    Bad(
        "object_on_itself",
        _text("{name: bowl, on: kitchen_counter", "{name: bowl, on: bowl"),
        "objects[0].on",
        "{name: bowl, on: bowl",
        ("'bowl' cannot rest on itself",),
    ),
    Bad(
        "negative_human_s",
        _text("human_s: 12.0", "human_s: -12.0"),
        "plan[1].steps[1].human_s",
        "human_s: -12.0",
        ("greater than or equal to 0", "Fix: use a number of at least 0"),
    ),
    Bad(
        "success_above_one",
        _text("{success: 0.85, duration_s: 30.0", "{success: 1.5, duration_s: 30.0"),
        "plan[2].steps[0].robot.success",
        "success: 1.5",
        ("less than or equal to 1", "Fix: use a number of at most 1"),
    ),
    Bad(
        "success_above_one_in_a_longer_abstract_step",
        _text("{success: 0.85, duration_s: 25.0", "{success: 1.5, duration_s: 25.0"),
        "plan[1].steps[0].robot.success",
        "success: 1.5",
        ("less than or equal to 1", "Fix: use a number of at most 1"),
    ),
    Bad(
        "too_few_arguments",
        _text("do: pickplace(bowl, coffee_table)", "do: pickplace(bowl)"),
        "plan[0].steps[0].do",
        "pickplace(bowl)",
        ("pickplace takes 2 argument(s), got 1", "Fix: write pickplace(obj, dest)"),
    ),
    Bad(
        "too_many_arguments",
        _text("pick_pour_place(package, bowl, coffee_table)", "pick_pour_place(package, bowl)"),
        "plan[2].steps[0].do",
        "pick_pour_place(package, bowl)",
        (
            "pick_pour_place takes 3 argument(s), got 2",
            "write pick_pour_place(obj, container, dest)",
        ),
    ),
    Bad(
        "two_objects_same_name",
        _text("aliases: [shears]}\n", "aliases: [shears]}\n  - {name: bowl, on: couch}\n"),
        "objects[3].name",
        "{name: bowl, on: couch}",
        ("the name 'bowl' is used twice", "Fix: give every furniture and object its own name"),
    ),
    Bad(
        "object_named_like_furniture",
        _text("aliases: [shears]}\n", "aliases: [shears]}\n  - {name: couch, on: coffee_table}\n"),
        "objects[3].name",
        "{name: couch, on: coffee_table}",
        ("the name 'couch' is used twice",),
    ),
    Bad(
        "unknown_top_level_field",
        _data(lambda d: d.update(timeout=60.0)),
        "timeout",
        "timeout: 60.0",
        ("unknown field `timeout`", "did you mean `timeout_s`?"),
    ),
    Bad(
        "misspelt_optional_step_field",
        _text("        human_s: 12.0\n", "        human_s: 12.0\n        human_s_estimate: true\n"),
        "plan[1].steps[1].human_s_estimate",
        "human_s_estimate: true",
        ("unknown field `human_s_estimate`", "did you mean `human_s_estimated`?"),
    ),
    Bad(
        "misspelt_capability_field",
        _text("duration_s: 60.0, recoverable: true,", "duration_s: 60.0, recoverabel: true,"),
        "plan[1].steps[1].robot.recoverabel",
        "recoverabel: true",
        ("unknown field `recoverabel`", "did you mean `recoverable`?"),
    ),
    Bad(
        "plan_violates_colocation",
        _data(_reverse_opening_steps),
        "plan[1].steps[0].do",
        "pick_open_place(",
        (
            "step 3 pick_open_place(scissors, package, coffee_table) cannot be done",
            "scissors must be at the same place as package "
            "(scissors is at kitchen counter, package at coffee table)",
            "Fix: reorder the steps",
        ),
    ),
    Bad(
        "plan_opens_twice",
        _data(_open_twice),
        "plan[1].steps[2].do",
        ("pick_open_place(", 2),
        ("step 5 pick_open_place(scissors, package, coffee_table)", "package must not be open"),
    ),
    Bad(
        "undeclared_state",
        _text("states: {open: false}", "states: {}"),
        "plan[1].steps[1].do",
        "pick_open_place(",
        # the condition needs the package closed, so the state to declare is `open: false`
        ("step 4", "package has no state 'open'", "declare `states: {open: false}` on it"),
    ),
    Bad(
        "primitive_without_parentheses",
        _text("do: pickplace(bowl, coffee_table)", "do: pickplace bowl coffee_table"),
        "plan[0].steps[0].do",
        "pickplace bowl coffee_table",
        ("'pickplace bowl coffee_table' is not a primitive", "Fix: write skill(arg, ...)"),
    ),
    Bad(
        "primitive_argument_not_a_name",
        _text("do: pickplace(bowl, coffee_table)", "do: pickplace(Bowl, coffee_table)"),
        "plan[0].steps[0].do",
        "pickplace(Bowl,",
        ("argument 'Bowl' of 'pickplace(Bowl, coffee_table)' is not a name",),
    ),
    Bad(
        "human_starts_at_unknown_furniture",
        _text("human: {start: couch}", "human: {start: armchair}"),
        "human.start",
        "start: armchair",
        ("furniture 'armchair' is not defined", "use one of: coffee_table, couch"),
    ),
    Bad(
        "robot_starts_outside_every_room",
        _text("robot: {start: [7.0, 1.2]}", "robot: {start: [50.0, 1.2]}"),
        "robot.start",
        "start: [50.0, 1.2]",
        ("(50.0, 1.2) is not inside any room", "Fix: put the start inside a room"),
    ),
    Bad(
        "top_level_list",
        lambda: dump([parsed("pour_package")]),
        "",
        1,
        ("the file must be a mapping of fields", "Fix: start with `name: my_task`"),
    ),
    Bad(
        "duplicate_top_level_key",
        _text("alpha: 10.0\n", "alpha: 10.0\nalpha: 5.0\n"),
        "alpha",
        "alpha: 5.0",
        ("`alpha` appears twice in one mapping", "Fix: keep one of them"),
    ),
    Bad(
        "duplicate_nested_key",
        _text("{name: bowl, on: kitchen_counter", "{name: bowl, name: dish, on: kitchen_counter"),
        "objects[0].name",
        "{name: bowl, name: dish",
        ("`name` appears twice in one mapping", "Fix: keep one of them"),
    ),
    Bad(
        "furniture_outside_its_room",
        _text("room: living_room, position: [7.0, 2.5]", "room: living_room, position: [2.0, 2.5]"),
        "furniture[1].position",
        "position: [2.0, 2.5]",
        ("(2.0, 2.5) is outside room 'living_room'", "Fix: move the position inside"),
    ),
    Bad(
        "furniture_in_unknown_room",
        _text("room: living_room, position: [7.0, 2.5]", "room: livingroom, position: [7.0, 2.5]"),
        "furniture[1].room",
        "room: livingroom",
        ("room 'livingroom' is not defined", "did you mean 'living_room'?"),
    ),
    Bad(
        "door_off_the_shared_wall",
        _text("position: [4.0, 2.5]}", "position: [3.0, 2.5]}"),
        "doors[0].position",
        "position: [3.0, 2.5]}",
        ("(3.0, 2.5) is not on the wall between kitchen and living_room",),
    ),
    # the audit's kinds (issue 17): each once a traceback, a hang or a silent nonsense
    Bad(
        "room_3000_m_wide",
        _text("size: [6.0, 5.0]}", "size: [3000.0, 5.0]}"),
        "rooms[1].size[0]",
        "size: [3000.0, 5.0]}",
        ("less than or equal to 100", "Fix: use a number of at most 100"),
    ),
    Bad(
        "room_1e5_m_wide",
        _text("size: [6.0, 5.0]}", "size: [1e5, 5.0]}"),
        "rooms[1].size[0]",
        "size: [1e5, 5.0]}",
        ("less than or equal to 100",),
    ),
    Bad(
        "rooms_too_far_apart",
        _text("corner: [4.0, 0.0]", "corner: [900.0, 0.0]"),
        "rooms[1].corner",
        "corner: [900.0, 0.0]",
        ("the rooms span 906 m along x, more than 200 m", "Fix: place the rooms"),
    ),
    Bad(
        "nested_10000_deep",
        _text("aliases: [shears]", "aliases: " + "[" * 10_000 + "]" * 10_000),
        "",
        "[[[[",
        ("nested more than 32 levels deep", "Fix: nest at most 32 levels"),
    ),
    Bad(
        "version_of_5000_digits",
        _text("version: 1", "version: " + "9" * 5000),
        "",
        "version: 999",
        ("a number longer than 30 digits", "Fix: write a whole number"),
    ),
    Bad(
        "duration_1e308_s",
        _text("duration_s: 60.0", "duration_s: 1e308"),
        "plan[1].steps[1].robot.duration_s",
        "duration_s: 1e308",
        ("less than or equal to 86400",),
    ),
    Bad(
        "human_s_1e308",
        _text("human_s: 12.0", "human_s: 1e308"),
        "plan[1].steps[1].human_s",
        "human_s: 1e308",
        ("less than or equal to 86400",),
    ),
    Bad(
        "alpha_1e308",
        _text("alpha: 10.0", "alpha: 1e308"),
        "alpha",
        "alpha: 1e308",
        ("less than or equal to 1000",),
    ),
    Bad(
        "speed_1e308",
        _text("robot_speed_m_s: 0.5", "robot_speed_m_s: 1e308"),
        "robot_speed_m_s",
        "robot_speed_m_s: 1e308",
        ("less than or equal to 10",),
    ),
    Bad(
        "file_over_1_mb",
        lambda: builtin_task_text("pour_package") + "# " + "x" * 1_000_000 + "\n",
        "",
        1,
        ("a task file is at most 1,000,000", "Fix: describe the task in fewer words"),
    ),
    Bad(
        "name_not_an_identifier",
        _text("name: pour_package", "name: Pour Package"),
        "name",
        "name: Pour Package",
        ("should match pattern", "Fix: use lower case letters, digits and underscores"),
    ),
]


def _expected_line(text: str, line: int | str | tuple[str, int]) -> int:
    if isinstance(line, int):
        return line
    marker, nth = (line, 1) if isinstance(line, str) else line
    hits = [i for i, row in enumerate(text.splitlines(), start=1) if marker in row]
    assert len(hits) >= nth, f"{marker!r} is on {len(hits)} lines"
    if isinstance(line, str):
        assert len(hits) == 1, f"{marker!r} is on lines {hits}"
    return hits[nth - 1]


def test_bad_file_ids_are_unique() -> None:
    assert len({b.id for b in BAD_FILES}) == len(BAD_FILES) >= 14


@pytest.mark.parametrize("bad", BAD_FILES, ids=[b.id for b in BAD_FILES])
def test_malformed_task_file(bad: Bad, tmp_path: Path) -> None:
    text = bad.make()
    assert text != builtin_task_text("pour_package")
    file = tmp_path / "broken_task.yaml"
    file.write_text(text, encoding="utf-8")
    line = _expected_line(text, bad.line)

    with pytest.raises(TaskFileError) as exc:
        load_task(file)

    error, message = exc.value, str(exc.value)
    assert error.path == str(file)
    assert "broken_task.yaml" in message
    assert "Fix:" in message
    assert re.search(r"broken_task\.yaml:\d", message)
    for words in bad.says:
        assert words in message
    assert len(error.problems) == 1, message
    (problem,) = error.problems
    assert problem.field == bad.field
    assert problem.line == line
    assert problem.fix
    prefix = f"{file}:{line}: {bad.field}: " if bad.field else f"{file}:{line}: "
    assert message.startswith(prefix), message
    assert message == problem.render(str(file))
    # parse_task reports the same thing under the name it is given
    with pytest.raises(TaskFileError) as again:
        parse_task(text, "same.yaml")
    assert again.value.problems == error.problems
    assert str(again.value).startswith(prefix.replace(str(file), "same.yaml"))


@pytest.mark.parametrize("typo", ["human_sec", "human_seconds"])
def test_misspelt_required_field_is_missing_and_suggested(typo: str) -> None:
    text = _swap(builtin_task_text("pour_package"), "human_s: 12.0", f"{typo}: 12.0")
    with pytest.raises(TaskFileError) as exc:
        parse_task(text, "typo.yaml")
    missing, unknown = exc.value.problems
    line = _expected_line(text, f"{typo}: 12.0")
    assert (missing.field, missing.message) == (
        "plan[1].steps[1].human_s",
        "a required field is missing",
    )
    assert missing.line == line - 1  # the step's first line, `- do: ...`
    assert (unknown.field, unknown.line) == (f"plan[1].steps[1].{typo}", line)
    # a step has no field `human_speed_m_s` (that is a task's): suggest the step's own field
    assert unknown.fix == (
        "remove it or correct its spelling; did you mean `human_s`? "
        "(fields here: do, human_s, human_s_estimated, robot)"
    )


def test_every_problem_is_listed(tmp_path: Path) -> None:
    text = _swap(
        builtin_task_text("pour_package"),
        "{name: bowl, on: kitchen_counter",
        "{name: bowl, on: sink",
    )
    text = _swap(text, "do: pickplace(bowl, ", "do: pickplce(bowl, ")
    file = tmp_path / "two_faults.yaml"
    file.write_text(text, encoding="utf-8")
    with pytest.raises(TaskFileError) as exc:
        load_task(file)
    message = str(exc.value)
    assert [p.field for p in exc.value.problems] == ["objects[0].on", "plan[0].steps[0].do"]
    assert message.startswith(f"{file}: 2 problems\n")
    assert message.count("Fix:") == 2
    assert "'sink' is not a furniture or object" in message
    assert "unknown skill 'pickplce'" in message


def test_recursive_yaml_alias_is_a_task_file_error() -> None:
    text = builtin_task_text("pour_package") + "extra: &loop [*loop]\n"
    with pytest.raises(TaskFileError) as exc:
        parse_task(text, "loop.yaml")
    assert "loop.yaml" in str(exc.value)
    assert "Fix:" in str(exc.value)


def test_non_finite_coordinates_are_rejected() -> None:
    # With a room at x = -inf, a furniture at x = -inf is "inside" it: the distances in the
    # forward model become inf and nan. Coordinates must be finite numbers.
    text = builtin_task_text("pour_package")
    text = _swap(text, "doors:\n  - {rooms: [kitchen, living_room], position: [4.0, 2.5]}\n", "")
    text = _swap(text, "corner: [0.0, 0.0]", "corner: [-.inf, 0.0]")
    text = _swap(text, "position: [1.0, 4.4]", "position: [-.inf, 4.4]")
    with pytest.raises(TaskFileError) as exc:
        parse_task(text, "infinite.yaml")
    fields = [p.field for p in exc.value.problems]
    assert any(f.startswith("rooms[0].corner") for f in fields), fields
    assert any(f.startswith("furniture[0].position") for f in fields), fields
    assert "finite" in str(exc.value)


# -- a property: any mutation gives a Task or a TaskFileError, nothing else ---------------

_JUNK: list[object] = [
    None,
    -1,
    "x",
    [],
    {},
    1e309,
    -1e309,
    0,
    True,
    "a" * 5000,
    "ünïcødé ☃ 名前 🚀",
    "pickplace(bowl, coffee_table)",
]

_PARSED = {name: parsed(name) for name in BUILTINS}


def _places(node: Any, path: tuple[Any, ...] = ()) -> list[tuple[tuple[Any, ...], bool]]:
    """Every (path, is_leaf) below ``node``; paths into mappings end with a key."""
    out: list[tuple[tuple[Any, ...], bool]] = []
    children = node.items() if isinstance(node, dict) else enumerate(node)
    for key, child in children:
        leaf = not isinstance(child, dict | list)
        out.append(((*path, key), leaf))
        if not leaf:
            out.extend(_places(child, (*path, key)))
    return out


def _parse_or_error(text: str, path: str) -> Task | TaskFileError:
    try:
        return parse_task(text, path)
    except TaskFileError as exc:
        return exc


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_any_mutation_gives_a_task_or_a_task_file_error(data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(BUILTINS), label="task")
    doc = copy.deepcopy(_PARSED[name])
    places = _places(doc)
    delete = data.draw(st.booleans(), label="delete")
    candidates = [p for p, leaf in places if (isinstance(p[-1], str) if delete else leaf)]
    path = data.draw(st.sampled_from(candidates), label="path")
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    if delete:
        del parent[path[-1]]
    else:
        parent[path[-1]] = copy.deepcopy(data.draw(st.sampled_from(_JUNK), label="value"))
    text = yaml.safe_dump(doc, allow_unicode=True)
    outcome = _parse_or_error(text, "mutated.yaml")  # any other exception fails the test
    if isinstance(outcome, Task):
        assert outcome.steps
        return
    assert "mutated.yaml" in str(outcome)
    lines = text.count("\n") + 1
    for problem in outcome.problems:
        assert problem.message
        assert problem.fix
        assert problem.line is None or 1 <= problem.line <= lines


_YAML_PIECES = [
    "on",
    "no",
    "yes",
    "off",
    "true",
    "False",
    "~",
    "null",
    "0x1F",
    "0o17",
    "017",
    "1_000",
    "+12",
    "-0",
    "1e3",
    "3.",
    ".inf",
    "-.Inf",
    ".nan",
    "2026-12-25",
    "12:30:00",
    "'quoted'",
    '"esc\\u00e9"',
    "plain words",
    "ünïcode",
]


@settings(max_examples=150, deadline=None)
@given(
    pieces=st.lists(st.sampled_from(_YAML_PIECES), min_size=1, max_size=8),
    task=st.sampled_from(BUILTINS),
)
def test_the_libyaml_data_pass_constructs_what_the_hardened_loader_does(
    pieces: list[str], task: str
) -> None:
    """The data of a task file is read with libyaml's parser under the hardened loader's
    constructors and resolvers (YAML 1.2 booleans, the digit limit): the same values, of the
    same types and order, as the pure-Python loader gives, on every built-in task and on
    mappings, lists, anchors and merge keys of scalars YAML 1.1 and 1.2 read apart."""
    from micobot import taskfile

    if not yaml.__with_libyaml__:
        pytest.skip("PyYAML without libyaml: both passes are the pure-Python loader")
    mapping = "\n".join(f"k{i}: {p}" for i, p in enumerate(pieces))
    listed = "\n".join(f"- {p}" for p in pieces)
    merged = f"base: &b\n  {pieces[0].join(['x: [', ']'])}\nmore:\n  <<: *b\n  y: {pieces[-1]}\n"
    flow = f"{pieces[0]}: [{', '.join(pieces)}]"
    for text in (builtin_task_text(task), mapping, listed, merged, flow):
        try:
            pure = yaml.load(text, Loader=taskfile._Loader)
        except yaml.YAMLError:  # not YAML: the data pass only reads what the first one read
            with pytest.raises(yaml.YAMLError):
                yaml.load(text, Loader=taskfile._DATA_LOADER)
            continue
        libyaml = yaml.load(text, Loader=taskfile._DATA_LOADER)
        assert repr(libyaml) == repr(pure)
