"""Prompts as versioned package data (``llm/prompts/*.yaml``), and how they become messages.

Each prompt file has an ``id`` and a ``version``, a ``system`` text, and in-context
``examples`` written for this project, each an ``input`` (a mapping) and an ``output``.
A question is the system text, the examples as user/assistant turns, then the input as
JSON after ``INPUT:``; every part answers in a fixed form (JSON, or a fenced code block)
that its parser checks. The system text's first line names the prompt and its version.
"""

from __future__ import annotations

import json
import string
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any

from micobot.dialog.phrasing import describe_primitive
from micobot.llm.client import Message
from micobot.program.metaplanner import offline_strategy
from micobot.task import Task
from micobot.yamldata import package_yaml

PROMPTS = ("understand", "metaplanner", "speak", "helpfulness", "human", "allocate", "costs")


@dataclass(frozen=True)
class Prompt:
    """One prompt file."""

    id: str
    version: int
    system: str
    examples: tuple[tuple[Mapping[str, Any], str], ...]

    def messages(self, data: Mapping[str, Any]) -> list[Message]:
        """The whole question for ``data`` (the input as the prompt's examples give it)."""
        header = f"# micobot prompt {self.id} v{self.version}\n"
        out: list[Message] = [{"role": "system", "content": header + self.system.strip()}]
        for example, answer in self.examples:
            out.append({"role": "user", "content": render_input(example)})
            out.append({"role": "assistant", "content": answer})
        out.append({"role": "user", "content": render_input(data)})
        return out


def render_input(data: Mapping[str, Any]) -> str:
    return "INPUT:\n" + json.dumps(data, ensure_ascii=False, separators=(", ", ": "))


def read_input(content: str) -> dict[str, Any]:
    """The input of a question's last user message (for servers and tests that script
    answers): the inverse of :func:`render_input`."""
    _, _, text = content.partition("INPUT:\n")
    data = json.loads(text)
    assert isinstance(data, dict)
    return data


@cache
def prompt(name: str) -> Prompt:
    """The prompt ``llm/prompts/<name>.yaml``."""
    if name not in PROMPTS:
        raise ValueError(f"unknown prompt {name!r}: one of {', '.join(PROMPTS)}")
    data = package_yaml("micobot.llm", "prompts", f"{name}.yaml")
    system = string.Template(str(data["system"])).safe_substitute(
        default_selection=offline_strategy().strip()
    )
    examples = []
    for example in data.get("examples", ()):
        output = example["output"]
        answer = output if isinstance(output, str) else json.dumps(output, ensure_ascii=False)
        examples.append((example["input"], answer.strip()))
    return Prompt(str(data["id"]), int(data["version"]), system, tuple(examples))


def prompt_id(messages: list[Message]) -> str:
    """Which prompt a question was built from (its system message's first line)."""
    first = messages[0]["content"].splitlines()[0] if messages else ""
    return first.removeprefix("# micobot prompt ").split(" ")[0]


def task_steps(task: Task) -> list[dict[str, Any]]:
    """The plan as the prompts show it: every low-level step with its abstract step."""
    return [
        {
            "step": s.number,
            "abstract": task.plan[s.abstract].name,
            "does": describe_primitive(task, s.index),
            "primitive": str(s.primitive),
        }
        for s in task.steps
    ]


def task_objects(task: Task) -> dict[str, list[str]]:
    """Each object and piece of furniture with the other names people use for it."""
    out = {o.name: list(o.aliases) for o in task.objects}
    out.update({f.name: list(f.aliases) for f in task.furniture})
    return out
