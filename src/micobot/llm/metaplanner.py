"""L1 by a language model: the dialog to a Program, with the paper's fault recovery around it.

:class:`LLMMetaPlanner` meets :class:`~micobot.program.metaplanner.MetaPlanner`. It asks
the ``metaplanner`` prompt for the turn's allocation code and, when the words call for it,
selection code (else the versioned default strategy runs). It never runs the code: the
planner runs it in the sandbox, and a program the sandbox rejects or that faults comes
back as ``feedback`` on the next try, shown to the model with its previous answer
(:func:`~micobot.program.metaplanner.run_with_recovery`: 2 re-queries, then 2 without the
newest utterance, then the offline meta-planner for the turn). A turn in which the person
said nothing needs no model: its program is the default strategy alone.
"""

from __future__ import annotations

import re
from typing import Any

from micobot.errors import ProgramError
from micobot.llm.client import LLMClient, Message, retry_message
from micobot.llm.prompts import prompt, task_steps
from micobot.program.api import Program
from micobot.program.metaplanner import Context, MetaPlanner, offline_strategy
from micobot.task import Task
from micobot.world import WorldState

_BLOCK = re.compile(r"```(?:python|py)?[ \t]*\n(.*?)```", re.DOTALL)
MAX_CODE = 4000


class LLMMetaPlanner:
    """Writes each turn's Program with a language model."""

    part = "meta"

    def __init__(self, task: Task, client: LLMClient) -> None:
        self.task, self.client = task, client
        self._steps = [
            {
                "step": s["step"],
                "abstract": self.task.steps[s["step"] - 1].abstract + 1,
                "does": s["does"],
            }
            for s in task_steps(task)
        ]
        self._abstract = [
            {"abstract": a + 1, "name": step.name, "steps": [s + 1 for s in task.bundles[a]]}
            for a, step in enumerate(task.plan)
        ]
        self._last: str | None = None

    def write(self, context: Context, *, feedback: str | None = None) -> Program:
        heard = context.heard
        if heard is None and feedback is None:
            # Nothing was said: no constraint to write, and the default strategy chooses
            # (also the paper's "ignore the newest utterance" tries). No call is made.
            return Program("", offline_strategy())
        data = {
            "steps": self._steps,
            "abstract_steps": self._abstract,
            "utterance": context.text if heard is not None else None,
            "heard": None
            if heard is None
            else {
                "act": heard.act.value,
                "robot_steps": [s + 1 for s in heard.robot_steps],
                "human_steps": [s + 1 for s in heard.human_steps],
            },
            "pending": [s + 1 for s in context.pending],
            "proposal": None
            if context.proposal is None
            else {
                "robot": [s + 1 for s in context.proposal[0]],
                "human": [s + 1 for s in context.proposal[1]],
            },
            "next_step": context.next_step + 1,
            "state": None if context.state is None else symbolic_state(context.state),
        }
        messages: list[Message] = prompt("metaplanner").messages(data)
        if feedback is not None:
            # the previous answer's program was rejected or faulted: a cached copy of it
            # must not be replayed on the next run
            self.client.forget_last(self.part)
        if feedback is not None and self._last is not None:
            messages += [
                {"role": "assistant", "content": self._last[:MAX_CODE]},
                {"role": "user", "content": retry_message(feedback)},
            ]
        text = self.client.complete(self.part, messages)
        self._last = text
        try:
            return read_program(text)
        except ProgramError:
            self.client.usage.invalid += 1
            self.client.forget(messages)
            raise


def symbolic_state(state: WorldState) -> dict[str, Any]:
    """The symbolic state as the prompt's input gives it: where each object rests, what is
    true of which thing, and where the robot and the person stand."""
    return {
        "objects": dict(sorted(state.locations.items())),
        "true": sorted(f"{entity}.{flag}" for entity, flag in state.flags),
        "robot_at": state.robot,
        "human_at": state.human,
    }


def read_program(text: str) -> Program:
    """The Program in a model's answer: a ```python block starting ``# allocation`` and an
    optional one starting ``# selection`` (the default strategy when absent).

    Raises:
        ProgramError: when there is no allocation block, or the code is too long.
    """
    blocks = [b.strip("\n") for b in _BLOCK.findall(text)]
    allocation = next((b for b in blocks if b.lstrip().startswith("# allocation")), None)
    selection = next((b for b in blocks if b.lstrip().startswith("# selection")), None)
    if allocation is None:
        raise ProgramError("the answer has no ```python block whose first line is '# allocation'")
    if len(allocation) + len(selection or "") > MAX_CODE:
        raise ProgramError(f"the code is longer than {MAX_CODE} characters")
    return Program(allocation + "\n", (selection + "\n") if selection else offline_strategy())


class CountedFallback:
    """The offline meta-planner as a language model's fall-back: each use is counted in
    the client's usage."""

    def __init__(self, inner: MetaPlanner, client: LLMClient) -> None:
        self.inner, self.client = inner, client

    def write(self, context: Context, *, feedback: str | None = None) -> Program:
        self.client.usage.fallback(LLMMetaPlanner.part, feedback or "no program of the model ran")
        # the model's last program did not run either: its cached copy goes too
        self.client.forget_last(LLMMetaPlanner.part)
        return self.inner.write(context, feedback=feedback)
