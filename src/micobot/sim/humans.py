"""Simulated humans with a hidden helpfulness and mood (the offline engine).

A :class:`HumanProfile` holds the hidden parameters; the robot's planner never reads them
(only the oracle baseline does). The offline human answers each request for help with a
fresh draw: it accepts a plain request with probability ``p_help``; a request that
explains an incapability, or a split that leaves it less to do than the robot asked for
before, is accepted with that probability raised by ``explain_bonus`` or ``split_bonus``
(by both for an explained split, or by the larger with ``bonuses="max"``; the paper's 55%
to 86% after negotiation). The same bonuses apply to every method.
With probability ``initiative`` per turn it takes the initiative: it volunteers for the
next abstract step, asks the robot to do the next step, or proposes to split the current
abstract step. With probability ``silence`` it answers nothing. ``mood`` only changes
how it speaks; its lines come from ``dialog/templates/human.yaml``, or from a
``phrasing`` hook (a language model words what the simulation decided: see
:class:`micobot.llm.human.LLMHumanPhrasing`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from micobot.dialog.acts import HumanAct, RobotAct, Speaker, Utterance
from micobot.dialog.grammar import activity, agree
from micobot.dialog.phrasing import choose, describe_steps, fill, main_object, templates
from micobot.interaction import HumanTurn, HumanView
from micobot.task import Task
from micobot.taskcache import BoundedCache, task_key


class Mood(StrEnum):
    POSITIVE = "positive"
    NEGATIVE = "negative"


class Bonuses(StrEnum):
    """How the explanation and split bonuses combine on one request."""

    ADD = "add"  # both, for a request both explained and split
    MAX = "max"  # only the larger: reasons and concessions persuade no more together

    @classmethod
    def parse(cls, name: str) -> Bonuses:
        """The rule of this name.

        Raises:
            ValueError: naming the rules, for any other name.
        """
        if name not in tuple(cls):
            raise ValueError(f"bonuses must be add or max, got {name!r}")
        return cls(name)


@dataclass(frozen=True)
class HumanProfile:
    """The hidden parameters of a simulated human.

    Attributes:
        p_help: The probability of accepting a plain request for help.
        mood: How it phrases things.
        initiative: The chance per turn of volunteering, asking or proposing a split.
        silence: The chance of saying nothing when spoken to.
        explain_bonus: Added to ``p_help`` once the robot has explained that it cannot do
            a step it asks for.
        split_bonus: Added to ``p_help`` for a split that leaves the human less to do than
            the robot's previous request.
        bonuses: How the two bonuses combine on one request.
    """

    p_help: float = 1.0
    mood: Mood = Mood.POSITIVE
    initiative: float = 0.0
    silence: float = 0.0
    explain_bonus: float = 0.25
    split_bonus: float = 0.25
    bonuses: Bonuses = Bonuses.ADD

    def __post_init__(self) -> None:
        object.__setattr__(self, "bonuses", Bonuses.parse(self.bonuses))
        for name in ("p_help", "initiative", "silence", "explain_bonus", "split_bonus"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {value}")


Phrasing = Callable[[Mapping[str, str]], "str | None"]
"""Words a decided line: given ``task``, ``mood``, ``robot_said``, ``decision`` (the
template key: ``accept``, ``reject``, ``volunteer``...), ``steps`` and ``robot_part`` in
words, return the line, or ``None`` for the template's."""


def word_line(
    task: Task,
    key: str,
    steps: tuple[int, ...],
    robot: tuple[int, ...],
    options: Sequence[str],
    rng: np.random.Generator,
    *,
    phrasing: Phrasing | None,
    mood: Mood,
    robot_said: str,
    task_words: str = "",
) -> str:
    """A simulated person's line for a decided ``key``: the ``phrasing`` hook's words, or
    one of ``options`` (the person's phrase bank) with its slots filled."""
    if phrasing is not None:
        text = phrasing(
            {
                "task": task.title,
                "mood": mood.value,
                "robot_said": robot_said,
                "decision": key,
                "steps": describe_steps(task, steps) if steps else "",
                "robot_part": describe_steps(task, robot) if robot else "",
            }
        )
        if text is not None:
            return text
    return agree(
        fill(
            choose(options, rng),
            task=task_words,
            steps=describe_steps(task, steps, rng),
            thing=main_object(task, steps or robot, rng),
            robot_part=describe_steps(task, robot, rng),
            human_part=describe_steps(task, steps, rng),
        ),
        task,
    )


class OfflineHuman:
    """A simulated human (see the module docstring).

    Args:
        profile: The hidden parameters.
        phrasing: Words each line the simulation decided (templates when ``None``, or when
            it returns ``None``). What the person does never depends on it.
    """

    label = "legacy@1"

    def __init__(self, profile: HumanProfile, *, phrasing: Phrasing | None = None) -> None:
        self.profile = profile
        self.phrasing = phrasing
        self._robot_said = ""
        self._rng = np.random.default_rng(0)
        self._task: Task | None = None
        self._explained: set[int] = set()
        self._last_request: int | None = None
        self.answers: list[tuple[str, bool]] = []  # (kind of request, accepted)

    def reset(self, task: Task, rng: np.random.Generator) -> Utterance | None:
        self._rng, self._task = rng, task
        self._explained, self._last_request = set(), None
        self.answers = []
        return self._say(HumanAct.OTHER, "opening", (), task=task_activity(task))

    def respond(self, view: HumanView) -> HumanTurn:
        said = view.robot_utterance
        self._robot_said = said.text if said is not None else ""
        if said is not None and said.human_steps and said.act is not RobotAct.RESPOND:
            return self._answer_request(view, said)
        if self._rng.random() < self.profile.silence:
            return HumanTurn()
        if said is None and self._rng.random() < self.profile.initiative:
            return self._take_initiative(view)
        if view.robot_succeeded is False:
            return HumanTurn(self._say(HumanAct.INFORM, "inform", (view.robot_did or 0,)))
        responded = said is not None and said.act is RobotAct.RESPOND
        if (responded or view.robot_succeeded) and self._rng.random() < 0.15:
            return HumanTurn(self._say(HumanAct.SMALLTALK, "smalltalk", ()))
        return HumanTurn()

    # -- answering the robot -------------------------------------------------------------

    def _answer_request(self, view: HumanView, said: Utterance) -> HumanTurn:
        steps = tuple(s for s in said.human_steps if s >= view.next_step)
        if not steps:
            return HumanTurn()
        if self._rng.random() < self.profile.silence:
            return HumanTurn()
        explain = split = 0.0
        kind = "plain"
        if said.act is RobotAct.EXPLAIN_INCAPABILITY:
            self._explained.update(steps)
        if self._explained & set(steps):
            explain, kind = self.profile.explain_bonus, "explained"
        if said.act is RobotAct.PROPOSE_SPLIT and (
            (self._last_request is not None and len(steps) < self._last_request) or said.robot_steps
        ):
            split, kind = self.profile.split_bonus, "split"
        self._last_request = len(steps)
        bonus = explain + split if self.profile.bonuses is Bonuses.ADD else max(explain, split)
        p = self.profile.p_help + bonus
        accepted = bool(self._rng.random() < min(1.0, p))
        self.answers.append((kind, accepted))
        if accepted:
            return HumanTurn(self._say(HumanAct.ACCEPT, "accept", steps), commits=steps)
        return HumanTurn(self._say(HumanAct.REJECT, "reject", steps))

    # -- taking the initiative -------------------------------------------------------------

    def _take_initiative(self, view: HumanView) -> HumanTurn:
        task, nxt = view.task, view.next_step
        if nxt >= len(task.steps):
            return HumanTurn()
        bundle = task.bundles[task.steps[nxt].abstract]
        rest = tuple(range(nxt, bundle.stop))
        choice = self._rng.integers(3)
        if choice == 0:
            return HumanTurn(self._say(HumanAct.VOLUNTEER, "volunteer", rest), commits=rest)
        if choice == 1 or len(rest) < 2:
            return HumanTurn(
                self._say(HumanAct.REQUEST_ROBOT, "request_robot", (nxt,), robot=(nxt,))
            )
        robot, human = rest[:-1], rest[-1:]
        line = self._say(HumanAct.PROPOSE_SPLIT, "propose_split", human, robot=robot)
        return HumanTurn(line, commits=human)

    # -- words ------------------------------------------------------------------------------

    def _say(
        self,
        act: HumanAct,
        key: str,
        steps: tuple[int, ...],
        *,
        robot: tuple[int, ...] = (),
        task: str = "",
    ) -> Utterance:
        assert self._task is not None
        options = templates("human")[key][self.profile.mood.value]
        text = word_line(
            self._task,
            key,
            steps,
            robot,
            options,
            self._rng,
            phrasing=self.phrasing,
            mood=self.profile.mood,
            robot_said=self._robot_said,
            task_words=task,
        )
        gives = act in (
            HumanAct.ACCEPT,
            HumanAct.REJECT,
            HumanAct.VOLUNTEER,
            HumanAct.PROPOSE_SPLIT,
        )
        human = steps if gives else ()
        return Utterance(Speaker.HUMAN, act, text, robot, human)


_ACTIVITIES: BoundedCache[str] = BoundedCache(64)


def task_activity(task: Task) -> str:
    """:func:`micobot.dialog.grammar.activity` of ``task`` (its title as a verb phrase, for a
    person's opening line), made once per task's content in a process: every episode's
    person opens with it, and wording it takes about 150 µs."""
    return _ACTIVITIES.get(task_key(task), lambda: activity(task))
