"""Human stationary costs for a new task, estimated by a language model (as in the paper).

:func:`estimate_costs` asks the ``costs`` prompt how many seconds a person needs for each
low-level step with everything within reach, and writes the numbers into the task file:
a step without ``human_s`` gets ``human_s: N`` and ``human_s_estimated: true``; a step
already marked estimated gets its number replaced; a number set by hand is left alone.
The edit is made in the text, so comments and layout survive, and the result is loaded
again before the file is replaced (atomically).
"""

from __future__ import annotations

import copy
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from micobot.dialog.phrasing import describe_primitive
from micobot.errors import TaskFileError
from micobot.llm.answers import CostsAnswer, read
from micobot.llm.client import AnswerError, LLMClient
from micobot.llm.prompts import prompt
from micobot.taskfile import parse_task, read_yaml

MIN_SECONDS, MAX_SECONDS = 0.1, 600.0


@dataclass(frozen=True)
class Estimate:
    """One step's estimate."""

    step: int  # 1-based
    does: str
    seconds: float
    previous: float | None  # the estimate it replaced, if any


def estimate_costs(path: Path, client: LLMClient, *, dry_run: bool = False) -> list[Estimate]:
    """Estimate and write the human costs a task file lacks (or has estimated before).

    Returns:
        The steps estimated, in plan order (empty when every cost is set by hand).

    Raises:
        TaskFileError: when the file is malformed in any other way.
        LanguageModelError: when the model gives no valid estimate.
    """
    text = path.read_text(encoding="utf-8")
    try:
        parse_task(text, str(path))
    except TaskFileError as exc:  # only missing costs may stand in the way
        if any(not p.field.endswith(".human_s") for p in exc.problems):
            raise
    root, data = read_yaml(text, str(path))
    nodes = _step_nodes(root)
    targets = []
    placeholder = copy.deepcopy(data)
    for (a, i), node in nodes.items():
        fields = placeholder["plan"][a]["steps"][i]
        if not isinstance(fields, dict):
            continue
        if "human_s" not in fields or fields.get("human_s_estimated") is True:
            targets.append((a, i, node, fields.get("human_s")))
            fields["human_s"] = 1.0
    task = parse_task(yaml.safe_dump(placeholder, sort_keys=False), str(path))
    if not targets:
        return []
    steps: list[dict[str, Any]] = [
        {"step": s.number, "does": describe_primitive(task, s.index)} for s in task.steps
    ]
    numbers = {(s.abstract, s.index - task.bundles[s.abstract].start): s.number for s in task.steps}

    def check(answer: str) -> list[float]:
        seconds = read(CostsAnswer, answer).seconds
        if len(seconds) != len(steps):
            raise AnswerError(
                f"seconds has {len(seconds)} numbers; give one per step, {len(steps)}"
            )
        for n, value in enumerate(seconds, start=1):
            if not MIN_SECONDS <= value <= MAX_SECONDS:
                raise AnswerError(
                    f"step {n}: {value} s is not between {MIN_SECONDS:g} and {MAX_SECONDS:g}"
                )
        return seconds

    data_in = {"task": task.title, "steps": steps}
    seconds = client.ask("costs", prompt("costs").messages(data_in), check)
    estimates, edits = [], []
    for a, i, node, previous in targets:
        number = numbers[(a, i)]
        value = round(float(seconds[number - 1]), 1)
        estimates.append(Estimate(number, str(steps[number - 1]["does"]), value, previous))
        edits.extend(_edits(text, node, value))
    if dry_run:
        return estimates
    new = text
    for start, end, insert in sorted(edits, reverse=True):
        new = new[:start] + insert + new[end:]
    parse_task(new, str(path))  # never write a file that no longer loads
    _replace(path, new)
    return estimates


def _step_nodes(root: yaml.Node | None) -> dict[tuple[int, int], yaml.MappingNode]:
    """Each low-level step's mapping node, by (abstract step, position in it)."""
    out: dict[tuple[int, int], yaml.MappingNode] = {}
    plan = _value(root, "plan")
    if not isinstance(plan, yaml.SequenceNode):
        return out
    for a, abstract in enumerate(plan.value):
        steps = _value(abstract, "steps")
        if isinstance(steps, yaml.SequenceNode):
            for i, step in enumerate(steps.value):
                if isinstance(step, yaml.MappingNode):
                    out[(a, i)] = step
    return out


def _value(node: yaml.Node | None, key: str) -> yaml.Node | None:
    if not isinstance(node, yaml.MappingNode):
        return None
    return next((v for k, v in node.value if getattr(k, "value", None) == key), None)


def _edits(text: str, node: yaml.MappingNode, seconds: float) -> list[tuple[int, int, str]]:
    """Text edits (start, end, new text) giving ``node`` the estimate."""
    offsets = _line_offsets(text)

    def at(mark: Any) -> int:
        return int(offsets[mark.line] + mark.column)

    value = _value(node, "human_s")
    if value is not None:  # re-estimate: replace the number in place
        return [(at(value.start_mark), at(value.end_mark), f"{seconds:g}")]
    flagged = _value(node, "human_s_estimated") is not None
    if node.flow_style:
        start = at(node.start_mark) + 1  # just inside the brace
        extra = "" if flagged else " human_s_estimated: true,"
        return [(start, start, f"human_s: {seconds:g},{extra} ")]
    key, do = next((k, v) for k, v in node.value if getattr(k, "value", None) == "do")
    indent = " " * key.start_mark.column
    end_of_line = text.find("\n", at(do.end_mark))
    end_of_line = len(text) if end_of_line == -1 else end_of_line
    lines = f"\n{indent}human_s: {seconds:g}"
    if not flagged:
        lines += f"\n{indent}human_s_estimated: true"
    return [(end_of_line, end_of_line, lines)]


def _line_offsets(text: str) -> list[int]:
    offsets, total = [0], 0
    for line in text.splitlines(keepends=True):
        total += len(line)
        offsets.append(total)
    return offsets


def _replace(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
