"""Reading task files: YAML to a validated :class:`~micobot.task.Task`, and the built-in tasks.

Validation happens in three passes, and every problem it finds names the file, the field
(with its line) and what to do:

1. YAML syntax, duplicate keys, and the field types and ranges of :mod:`micobot.task`;
2. references between fields: furniture in rooms, objects on existing things, no object
   resting on itself, unique names and aliases, primitives naming known skills with the
   right arguments;
3. the plan itself, run through the forward model from the initial state, so a step whose
   preconditions do not hold where it stands in the plan is reported with its number.
"""

from __future__ import annotations

import difflib
import hashlib
import re
from collections.abc import Iterator, Sequence
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from micobot.errors import PreconditionError, Problem, TaskFileError, UnknownTaskError
from micobot.skills import DEFAULT_SKILLS, ParamKind, SkillLibrary
from micobot.task import (
    AbstractStep,
    AgentStart,
    Capability,
    Door,
    Furniture,
    LowLevelStep,
    Room,
    Task,
    TaskObject,
)
from micobot.world import World

FieldPath = tuple[str | int, ...]

_MODEL_AT: dict[tuple[str, ...], type[BaseModel]] = {
    (): Task,
    ("rooms",): Room,
    ("doors",): Door,
    ("furniture",): Furniture,
    ("objects",): TaskObject,
    ("human",): AgentStart,
    ("robot",): AgentStart,
    ("plan",): AbstractStep,
    ("plan", "steps"): LowLevelStep,
    ("plan", "steps", "robot"): Capability,
}


def _fields_at(path: FieldPath) -> list[str]:
    """The fields allowed in the mapping that holds the last part of ``path``."""
    where = tuple(p for p in path[:-1] if isinstance(p, str))
    model = _MODEL_AT.get(where)
    return sorted(model.model_fields) if model else []


MAX_FILE_BYTES = 1_000_000
"""The largest task file read (the built-in tasks are under 20 KB)."""
MAX_DEPTH = 32
"""The deepest YAML nesting read (a task needs 6; 10,000 levels overflowed the stack)."""
MAX_DIGITS = 30
"""The longest integer read (a 5,000-digit one cannot even be converted by default)."""
MAX_EXTENT_M = 200.0
"""The widest span of the rooms along either axis (the grid has a cell every 0.5 m)."""


class _Loader(yaml.SafeLoader):
    """YAML 1.2 booleans: only ``true``/``false``, so ``on:`` and ``no`` stay words.

    PyYAML follows YAML 1.1, where the key ``on`` (``objects[].on``, ``states: {on: ...}``)
    would silently become ``True``. Nesting deeper than :data:`MAX_DEPTH` and integers
    longer than :data:`MAX_DIGITS` are YAML errors with their line, not a stack overflow
    or Python's digit limit.
    """

    _depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark  # type: ignore[no-untyped-call]
                raise yaml.composer.ComposerError(
                    None, None, f"the YAML is nested more than {MAX_DEPTH} levels deep", mark
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_yaml_int(self, node: Any) -> Any:
        if len(str(node.value).replace("_", "").lstrip("+-")) > MAX_DIGITS:
            raise yaml.constructor.ConstructorError(
                None, None, f"a number longer than {MAX_DIGITS} digits", node.start_mark
            )
        # not super(): the libyaml loader below constructs with this function too
        return yaml.constructor.SafeConstructor.construct_yaml_int(self, node)


_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_yaml_int)


_Loader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:bool",
    re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
    list("tTfF"),
)


if yaml.__with_libyaml__:
    from yaml._yaml import CParser  # libyaml's parser, which yaml.cyaml builds its loaders on

    class _DataLoader(CParser, yaml.constructor.SafeConstructor, yaml.resolver.Resolver):
        """:class:`_Loader`'s constructors and resolvers over libyaml's parser: the data of a
        document the pure-Python pass (:func:`_parse_yaml`) has already composed and checked
        (its depth, keys, anchors), so the same data, read in a fifth of the time."""

        yaml_constructors = _Loader.yaml_constructors  # its int limit included
        yaml_implicit_resolvers = _Loader.yaml_implicit_resolvers  # its YAML 1.2 booleans

        def __init__(self, stream: str) -> None:
            CParser.__init__(self, stream)
            yaml.constructor.SafeConstructor.__init__(self)
            yaml.resolver.Resolver.__init__(self)

    _DATA_LOADER: type = _DataLoader
else:  # a PyYAML built without libyaml
    _DATA_LOADER = _Loader


def task_sha256(task: Task) -> str:
    """The SHA-256 of a task's content (every field, canonically; comments and layout of
    its file do not count). Sweep keys and trained models carry it, so an edited task,
    even one that keeps its name, is never taken for the one they were made with."""
    return hashlib.sha256(task.model_dump_json().encode("utf-8")).hexdigest()


_NOT_THE_WORLD = {"alpha", "version", "title", "description", "notes"}


_GRAMMAR = {"plural"}  # how a thing's name is spoken, not what it is


def world_sha256(task: Task) -> str:
    """The SHA-256 of what a trained model learned from: the task's content but for its
    human-effort factor, version, prose and grammar (an alpha variant keeps its models)."""
    exclude: dict[str, Any] = dict.fromkeys(_NOT_THE_WORLD, True)
    exclude |= {group: {"__all__": _GRAMMAR} for group in ("objects", "furniture")}
    data = task.model_dump_json(exclude=exclude)
    return hashlib.sha256(data.encode("utf-8")).hexdigest()


def builtin_tasks() -> tuple[str, ...]:
    """The names of the tasks that ship with micobot."""
    folder = resources.files("micobot") / "tasks"
    return tuple(
        sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))
    )


def builtin_task_text(name: str) -> str:
    """The YAML text of a built-in task.

    Raises:
        UnknownTaskError: when no built-in task has that name.
    """
    if name not in builtin_tasks():
        raise UnknownTaskError(_unknown_message(name))
    return (resources.files("micobot") / "tasks" / f"{name}.yaml").read_text(encoding="utf-8")


def load_task(spec: str | Path, skills: SkillLibrary = DEFAULT_SKILLS) -> Task:
    """Load a built-in task by name, or a task file by path.

    Raises:
        UnknownTaskError: when ``spec`` is neither a built-in name nor an existing file.
        TaskFileError: when the file is malformed; the message lists every problem found.
    """
    text = str(spec)
    if isinstance(spec, str) and text in builtin_tasks():
        if skills is DEFAULT_SKILLS:
            return _load_builtin(text)
        return parse_task(builtin_task_text(text), f"{text}.yaml (built-in)", skills)
    path = Path(spec)
    if not path.is_file():
        looks_like_a_path = (
            isinstance(spec, Path) or "/" in text or text.endswith((".yaml", ".yml"))
        )
        if looks_like_a_path:
            raise UnknownTaskError(f"no task file at {text}: check the path")
        raise UnknownTaskError(_unknown_message(text))
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise TaskFileError(str(path), [_too_big(path.stat().st_size)])
        content = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskFileError(
            str(path), [Problem("", f"cannot read the file ({exc})", "give a readable UTF-8 file")]
        ) from exc
    return parse_task(content, str(path), skills)


@cache
def _load_builtin(name: str) -> Task:
    return parse_task(builtin_task_text(name), f"{name}.yaml (built-in)")


def _unknown_message(name: str) -> str:
    names = builtin_tasks()
    close = difflib.get_close_matches(name, names, n=1)
    hint = f"did you mean '{close[0]}'? " if close else ""
    return (
        f"unknown task '{name}': {hint}built-in tasks are {', '.join(names)}; "
        "otherwise give the path of a task file (.yaml)"
    )


def parse_task(text: str, path: str = "<string>", skills: SkillLibrary = DEFAULT_SKILLS) -> Task:
    """Validate the YAML text of a task file.

    Args:
        text: The file's contents.
        path: The name to use in error messages.
        skills: The skill library primitives may use.

    Raises:
        TaskFileError: naming ``path``, each offending field and its line, and a fix.
    """
    if len(text) > MAX_FILE_BYTES:
        raise TaskFileError(path, [_too_big(len(text))])
    root, data = _parse_yaml(text, path)
    if not isinstance(data, dict):
        raise TaskFileError(
            path,
            [
                Problem(
                    "",
                    "the file must be a mapping of fields",
                    "start with `name: my_task` and see docs/tasks.md for the fields",
                    1,
                )
            ],
        )
    try:
        task = Task.model_validate(data)
    except ValidationError as exc:
        raise TaskFileError(path, _schema_problems(exc, data, root)) from None
    problems = [_locate(p, f, fix, root) for p, f, fix in _extent_problems(task)]
    if not problems:  # rooms too far apart: what else is wrong follows from it
        problems = [_locate(p, f, fix, root) for p, f, fix in _reference_problems(task, skills)]
    if not problems:
        problems = [_locate(p, f, fix, root) for p, f, fix in _plan_problems(task, skills)]
    if problems:
        raise TaskFileError(path, problems)
    return task


def _too_big(size: int) -> Problem:
    return Problem(
        "",
        f"the file is {size:,} bytes; a task file is at most {MAX_FILE_BYTES:,}",
        "describe the task in fewer words (the built-in tasks are under 20 KB)",
        1,
    )


# -- pass 1: YAML and schema -------------------------------------------------------------


def read_yaml(text: str, path: str) -> tuple[yaml.Node | None, Any]:
    """A task file's YAML: its node tree (with positions) and its data, read the way task
    files are (YAML 1.2 booleans, no alias bombs).

    Raises:
        TaskFileError: for invalid YAML.
    """
    return _parse_yaml(text, path)


def schema_problems(exc: ValidationError, data: Any, root: yaml.Node | None) -> list[Problem]:
    """A pydantic error on data read by :func:`read_yaml` as :class:`Problem` rows, each
    with its field, line and fix (how every YAML file of ours reports a schema error)."""
    return _schema_problems(exc, data, root)


def _parse_yaml(text: str, path: str) -> tuple[yaml.Node | None, Any]:
    try:
        root = yaml.compose(text, Loader=_Loader)
        _check_nodes(root, path)
        return root, yaml.load(text, Loader=_DATA_LOADER)  # _Loader's safe constructors
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        at = mark.line + 1 if mark is not None else None
        what = exc.problem or "invalid YAML"
        fix = "fix the YAML syntax at that line"
        if what.startswith("the YAML is nested"):
            fix = f"nest at most {MAX_DEPTH} levels (a task needs 6)"
        elif what.startswith("a number longer"):
            fix = "write a whole number of at most 30 digits"
        raise TaskFileError(path, [Problem("", f"invalid YAML: {what}", fix, at)]) from None
    except yaml.YAMLError as exc:
        raise TaskFileError(
            path, [Problem("", f"invalid YAML: {exc}", "fix the YAML syntax")]
        ) from None


_MAX_YAML_NODES = 200_000
"""More nodes than this (counting each alias expansion) is an alias bomb, not a task."""


def _check_nodes(root: yaml.Node | None, path: str) -> None:
    """Reject duplicate keys (PyYAML keeps the last silently), self-referring anchors and
    alias bombs, each with the field where it happens."""
    budget = [_MAX_YAML_NODES]

    def walk(node: yaml.Node, where: FieldPath, stack: set[int]) -> None:
        budget[0] -= 1
        if budget[0] < 0:
            raise TaskFileError(
                path,
                [
                    Problem(
                        _format_path(where),
                        "the YAML expands to too many nodes (aliases)",
                        "write the task without repeating anchors",
                        node.start_mark.line + 1,
                    )
                ],
            )
        if id(node) in stack:
            raise TaskFileError(
                path,
                [
                    Problem(
                        _format_path(where),
                        "a YAML anchor refers to itself",
                        "remove the alias that points back into its own anchor",
                        node.start_mark.line + 1,
                    )
                ],
            )
        if isinstance(node, yaml.MappingNode):
            seen: set[str] = set()
            for key, value in node.value:
                name = str(key.value)
                if name in seen:
                    raise TaskFileError(
                        path,
                        [
                            Problem(
                                _format_path((*where, name)),
                                f"`{name}` appears twice in one mapping",
                                "keep one of them",
                                key.start_mark.line + 1,
                            )
                        ],
                    )
                seen.add(name)
                walk(value, (*where, name), stack | {id(node)})
        elif isinstance(node, yaml.SequenceNode):
            for i, item in enumerate(node.value):
                walk(item, (*where, i), stack | {id(node)})

    if root is not None:
        walk(root, (), set())


def _schema_problems(exc: ValidationError, data: Any, root: yaml.Node | None) -> list[Problem]:
    problems: list[Problem] = []
    seen: set[FieldPath] = set()
    errors = [(e, _data_path(e["loc"], data, e["type"] == "missing")) for e in exc.errors()]
    deeper = [p for e, p in errors if e["type"] != "too_short"]
    for error, path in errors:
        if path in seen:  # a union reports once per alternative; the first says enough
            continue
        if error["type"] == "too_short" and any(
            p[: len(path)] == path and p != path for p in deeper
        ):
            continue  # a list left empty because its items failed: the items say why
        seen.add(path)
        message, fix = _explain(error, path)
        problems.append(_locate(path, message, fix, root))
    return problems


def _data_path(loc: tuple[str | int, ...], data: Any, missing: bool) -> FieldPath:
    """Keep the parts of a pydantic location that index the data (drop union member tags)."""
    path: list[str | int] = []
    for i, part in enumerate(loc):
        last = i == len(loc) - 1
        if isinstance(data, dict) and part in data:  # noqa: SIM114 (one branch each, for the type checker)
            data = data[part]
        elif isinstance(data, list) and isinstance(part, int) and 0 <= part < len(data):
            data = data[part]
        elif not (missing and last):
            continue
        path.append(part)
    return tuple(path)


def _explain(error: Any, path: FieldPath) -> tuple[str, str]:
    kind, ctx = error["type"], error.get("ctx") or {}
    name = str(path[-1]) if path else "field"
    if kind == "missing" and name == "human_s":
        return "a required field is missing", (
            "add `human_s:`, the seconds a person needs with everything within reach, or "
            "have a language model estimate it: `micobot tasks estimate-costs FILE --engine llm`"
        )
    if kind == "missing":
        return "a required field is missing", f"add `{name}:` (see docs/tasks.md)"
    if kind == "extra_forbidden":
        allowed = _fields_at(path)
        close = difflib.get_close_matches(name, allowed, n=1)
        hint = f"; did you mean `{close[0]}`?" if close else ""
        if allowed:
            hint += f" (fields here: {', '.join(allowed)})"
        return f"unknown field `{name}`", f"remove it or correct its spelling{hint}"
    if "fix" in ctx:
        return str(error["msg"]), str(ctx["fix"])
    fixes = {
        "string_pattern_mismatch": "use lower case letters, digits and underscores, starting "
        "with a letter (e.g. coffee_table)",
        "greater_than_equal": f"use a number of at least {ctx.get('ge')}",
        "greater_than": f"use a number above {ctx.get('gt')}",
        "less_than_equal": f"use a number of at most {ctx.get('le')}",
        "less_than": f"use a number below {ctx.get('lt')}",
        "too_short": f"give at least {ctx.get('min_length')} item(s)",
        "too_long": f"give at most {ctx.get('max_length')} item(s)",
        "finite_number": "write a finite number",
        "float_parsing": "write a number",
        "float_type": "write a number",
        "int_parsing": "write a whole number",
        "int_type": "write a whole number",
        "int_from_float": "write a whole number",
        "bool_parsing": "write true or false",
        "bool_type": "write true or false",
        "string_type": "write text",
        "tuple_type": "write a list, e.g. [1.0, 2.5]",
        "list_type": "write a list",
        "model_type": "write a mapping of fields",
        "model_attributes_type": "write a mapping of fields",
        "dict_type": "write a mapping",
    }
    return str(error["msg"]).rstrip("."), fixes.get(kind, "see docs/tasks.md for the format")


def _locate(path: FieldPath, message: str, fix: str, root: yaml.Node | None) -> Problem:
    return Problem(_format_path(path), message, fix, _line_of(root, path))


def _format_path(path: FieldPath) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out


def _line_of(root: yaml.Node | None, path: FieldPath) -> int | None:
    node, line = root, (root.start_mark.line + 1 if root is not None else None)
    for part in path:
        if isinstance(node, yaml.MappingNode):
            match = next(((k, v) for k, v in node.value if k.value == part), None)
            if match is None:
                return line
            line, node = match[0].start_mark.line + 1, match[1]
        elif (
            isinstance(node, yaml.SequenceNode) and isinstance(part, int) and part < len(node.value)
        ):
            node = node.value[part]
            line = node.start_mark.line + 1
        else:
            return line
    return line


# -- pass 2: references ------------------------------------------------------------------

_Found = tuple[FieldPath, str, str]


def _reference_problems(task: Task, skills: SkillLibrary) -> Iterator[_Found]:
    yield from _name_problems(task)
    rooms = {r.name: r for r in task.rooms}
    for i, f in enumerate(task.furniture):
        if f.room not in rooms:
            yield (
                ("furniture", i, "room"),
                f"room '{f.room}' is not defined",
                _choose(f.room, rooms),
            )
        elif not rooms[f.room].contains(f.position):
            yield (
                ("furniture", i, "position"),
                f"{f.position} is outside room '{f.room}'",
                "move the position inside the room's corner and size, or change the room",
            )
    for i, d in enumerate(task.doors):
        for j, name in enumerate(d.rooms):
            if name not in rooms:
                yield (
                    ("doors", i, "rooms", j),
                    f"room '{name}' is not defined",
                    _choose(name, rooms),
                )
        if all(n in rooms for n in d.rooms):
            if d.rooms[0] == d.rooms[1]:
                yield ("doors", i, "rooms"), "a door joins two different rooms", "name two rooms"
            elif not all(rooms[n].contains(d.position) for n in d.rooms):
                yield (
                    ("doors", i, "position"),
                    f"{d.position} is not on the wall between {d.rooms[0]} and {d.rooms[1]}",
                    "put the door on the boundary the two rooms share",
                )
    yield from _object_problems(task)
    for key in ("human", "robot"):
        start = getattr(task, key).start
        if isinstance(start, str):
            if task.furniture_named(start) is None:
                names = {f.name for f in task.furniture}
                yield (key, "start"), f"furniture '{start}' is not defined", _choose(start, names)
        elif not any(r.contains(start) for r in task.rooms):
            yield (key, "start"), f"{start} is not inside any room", "put the start inside a room"
    yield from _primitive_problems(task, skills)


def _choose(name: str, names: Sequence[str] | dict[str, Any] | set[str]) -> str:
    options = sorted(names)
    close = difflib.get_close_matches(name, options, n=1)
    hint = f"did you mean '{close[0]}'? " if close else ""
    return f"{hint}use one of: {', '.join(options)}"


def _extent_problems(task: Task) -> Iterator[_Found]:
    """Rooms spread wider than :data:`MAX_EXTENT_M`: a grid too large to lay out."""
    for axis, name in enumerate("xy"):
        low = min(r.corner[axis] for r in task.rooms)
        high = max(r.corner[axis] + r.size[axis] for r in task.rooms)
        if high - low > MAX_EXTENT_M:
            far = max(range(len(task.rooms)), key=lambda i: abs(task.rooms[i].corner[axis]))
            yield (
                ("rooms", far, "corner"),
                f"the rooms span {high - low:g} m along {name}, more than {MAX_EXTENT_M:g} m",
                "place the rooms next to each other, within 200 m a side",
            )
            return


def _name_problems(task: Task) -> Iterator[_Found]:
    seen_rooms: set[str] = set()
    for i, r in enumerate(task.rooms):
        if r.name in seen_rooms:
            yield ("rooms", i, "name"), f"two rooms are named '{r.name}'", "rename one of them"
        seen_rooms.add(r.name)
    reserved = {
        f"{k}_start" for k in ("human", "robot") if not isinstance(getattr(task, k).start, str)
    }
    owners: dict[str, str] = {}
    entities: list[tuple[str, int, Furniture | TaskObject]] = [
        ("furniture", i, e) for i, e in enumerate(task.furniture)
    ]
    entities += [("objects", i, e) for i, e in enumerate(task.objects)]
    for group, i, e in entities:
        if e.name in owners or e.name in reserved:
            yield (
                (group, i, "name"),
                f"the name '{e.name}' is used twice",
                "give every furniture and object its own name",
            )
        owners[e.name] = e.name
    spoken: dict[str, str] = {e.name.replace("_", " "): e.name for _, _, e in entities}
    for group, i, e in entities:
        for j, alias in enumerate(e.aliases):
            key = " ".join(alias.lower().split())
            if not key:
                yield (group, i, "aliases", j), "an alias is empty", "remove it"
            elif spoken.get(key, e.name) != e.name:
                yield (
                    (group, i, "aliases", j),
                    f"the alias '{alias}' already names '{spoken[key]}'",
                    "give each alias to one thing only",
                )
            else:
                spoken[key] = e.name


def _object_problems(task: Task) -> Iterator[_Found]:
    furniture = {f.name for f in task.furniture}
    objects = {o.name: o for o in task.objects}
    for i, o in enumerate(task.objects):
        if o.on == o.name:
            yield (
                ("objects", i, "on"),
                f"'{o.name}' cannot rest on itself",
                "name the furniture or object it rests on",
            )
        elif o.on not in furniture and o.on not in objects:
            yield (
                ("objects", i, "on"),
                f"'{o.on}' is not a furniture or object",
                _choose(o.on, furniture | set(objects)),
            )
    for i, o in enumerate(task.objects):
        chain, below = [o.name], o.on
        while below in objects and below not in chain:
            chain.append(below)
            below = objects[below].on
        if below == o.name and len(chain) > 1 and o.name == min(chain):  # report each cycle once
            loop = " on ".join([*chain, o.name])
            yield (
                ("objects", i, "on"),
                f"objects rest on each other in a cycle ({loop})",
                "make one of them rest on furniture",
            )


def _primitive_problems(task: Task, skills: SkillLibrary) -> Iterator[_Found]:
    objects = {o.name for o in task.objects}
    places = objects | {f.name for f in task.furniture}
    for a, abstract in enumerate(task.plan):
        for s, low in enumerate(abstract.steps):
            where: FieldPath = ("plan", a, "steps", s, "do")
            prim = low.do
            if prim.skill not in skills:
                yield where, f"unknown skill '{prim.skill}'", _choose(prim.skill, set(skills))
                continue
            skill = skills[prim.skill]
            if len(prim.args) != len(skill.params):
                yield (
                    where,
                    f"{prim.skill} takes {len(skill.params)} argument(s), got {len(prim.args)}",
                    f"write {skill.signature}",
                )
                continue
            for param, arg in zip(skill.params, prim.args, strict=True):
                allowed = objects if param.kind is ParamKind.OBJECT else places
                if arg not in allowed:
                    kind = (
                        "an object" if param.kind is ParamKind.OBJECT else "a furniture or object"
                    )
                    yield (
                        where,
                        f"'{arg}' ({param.name} of {prim.skill}) is not {kind} of this task",
                        _choose(arg, allowed),
                    )


# -- pass 3: the plan through the forward model ------------------------------------------


def _plan_problems(task: Task, skills: SkillLibrary) -> Iterator[_Found]:
    world = World(task, skills)
    try:
        world.rollout(world.initial_state(), task.steps)
    except PreconditionError as exc:
        step = task.steps[(exc.step or 1) - 1]
        offset = step.index - task.bundles[step.abstract].start
        yield (
            ("plan", step.abstract, "steps", offset, "do"),
            f"step {exc.step} {exc.primitive} cannot be done where it stands in the plan: "
            + "; ".join(exc.unmet),
            "reorder the steps, add a step that makes the condition true, or fix the "
            "initial states and locations",
        )
