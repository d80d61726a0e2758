"""The simulated person v2: decides from the robot's words, remembers, and gets annoyed.

Description:
    A person with a hidden helpfulness ``p_help`` and mood (the setting) and a family's
    parameters (:class:`~micobot.people.profile.PersonParameters`). Each turn it hears the
    robot's line as text (:class:`~micobot.people.hearing.Listener`; it is never handed the
    robot's structured act) and answers what it understood:

    - A request it can pin to steps it accepts with probability
      ``p + explain_bonus [the robot, for the first time, said it cannot do one of
      them] + split_bonus [it asks strictly less than the refused request before: fewer
      steps or fewer seconds] - refusal_memory x [times it refused one of them before] -
      annoyance x [times running the same request came with nothing new]``, clipped to
      [0, 1], where ``p = acceptance_floor + (1 - acceptance_floor) x p_help``. A person
      in a negative mood is ``negative_annoyance`` times as easily
      annoyed. Agreeing commits it to exactly the steps it understood.
    - A request it cannot pin to steps ("Could you open the bowl?"), it asks back about.
    - When the robot did not speak, it may take the initiative with a chance that grows
      with its helpfulness (``initiative x (initiative_floor + (1 - initiative_floor) x
      p_help)``, times ``negative_initiative`` in a negative mood, plus ``waiting`` on the
      same scale when the robot waited): it volunteers for the rest of the current
      abstract step (more often the more helpful it is), asks the robot to do the next
      step (the less helpful), or proposes a split. It tells the robot when it failed, and
      sometimes makes a remark.

Its words come from its own phrase bank (``people/phrases.yaml``), which is never used to
train, tune or test the robot's parser. Each line carries the act the person meant (the
oracle the metrics and the plain policies read); the robot's own stack reads the words.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from functools import cache
from typing import Any

import numpy as np

from micobot.dialog.acts import HumanAct, Speaker, Utterance
from micobot.interaction import HumanTurn, HumanView
from micobot.people.hearing import Heard, Listener, listener
from micobot.people.profile import PersonProfile
from micobot.sim.humans import HumanProfile, Mood, Phrasing, task_activity, word_line
from micobot.task import Task
from micobot.yamldata import package_yaml

_ACTS = {
    "opening": HumanAct.OTHER,
    "accept": HumanAct.ACCEPT,
    "reject": HumanAct.REJECT,
    "reject_again": HumanAct.REJECT,
    "annoyed": HumanAct.REJECT,
    "clarify": HumanAct.OTHER,
    "volunteer": HumanAct.VOLUNTEER,
    "request_robot": HumanAct.REQUEST_ROBOT,
    "propose_split": HumanAct.PROPOSE_SPLIT,
    "inform": HumanAct.INFORM,
    "smalltalk": HumanAct.SMALLTALK,
}

_GIVES = (HumanAct.ACCEPT, HumanAct.REJECT, HumanAct.VOLUNTEER, HumanAct.PROPOSE_SPLIT)
"""Acts whose steps are the person's (accepted, refused, offered)."""


@cache
def phrases() -> Mapping[str, Any]:
    """The person's phrase bank (``people/phrases.yaml``)."""
    data = package_yaml("micobot.people", "phrases.yaml")
    assert isinstance(data, dict), "phrases.yaml is a mapping"
    return data


class Person:
    """A simulated person v2 (see the module docstring).

    Args:
        setting: The hidden helpfulness, mood and silence. An ``initiative`` of 0 silences
            the person's initiative (what RECB, B2 and R-init ask); any other value leaves
            it to the family's parameters.
        profile: The family.
        phrasing: Words each line the person decided (its phrase bank when ``None``, or
            when it returns ``None``); what the person does never depends on it.
    """

    def __init__(
        self, setting: HumanProfile, profile: PersonProfile, *, phrasing: Phrasing | None = None
    ) -> None:
        self.setting, self.profile, self.phrasing = setting, profile, phrasing
        self.parameters = profile.parameters
        self.label = profile.label
        self._rng = np.random.default_rng(0)
        self._task: Task | None = None
        self._listener: Listener | None = None
        self._robot_said = ""
        self._clear()

    def _clear(self) -> None:
        self._explained: set[int] = set()
        self._refused: Counter[int] = Counter()
        self._last_asked: tuple[int, ...] = ()
        self._last_seconds = 0.0
        self._last_refused = False
        self._repeats = 0
        self.answers: list[tuple[str, bool]] = []  # (kind of request, accepted)

    def reset(self, task: Task, rng: np.random.Generator) -> Utterance | None:
        self._rng, self._task = rng, task
        self._listener = listener(task)
        self._clear()
        return self._say("opening", (), task=task_activity(task))

    def respond(self, view: HumanView) -> HumanTurn:
        assert self._listener is not None, "reset() starts an episode"
        said = view.robot_utterance
        self._robot_said = said.text if said is not None else ""
        heard = self._listener.read(said.text, view.next_step) if said is not None else None
        if heard is not None and heard.asks:
            return self._answer(view, heard)
        if self._rng.random() < self.setting.silence:
            return HumanTurn()
        waited = said is None and view.robot_did is None
        if said is None and self._rng.random() < self._initiative(waited):
            return self._take_initiative(view)
        if view.robot_succeeded is False:
            return HumanTurn(self._say("inform", (view.robot_did or 0,)))
        spoke_or_did = said is not None or bool(view.robot_succeeded)
        if spoke_or_did and self._rng.random() < self.parameters.smalltalk:
            return HumanTurn(self._say("smalltalk", ()))
        return HumanTurn()

    # -- answering the robot -------------------------------------------------------------

    def _answer(self, view: HumanView, heard: Heard) -> HumanTurn:
        assert self._task is not None
        steps = tuple(s for s in heard.asked if s >= view.next_step)
        if self._rng.random() < self.setting.silence:
            return HumanTurn()
        if heard.unclear or not steps:
            return HumanTurn(self._say("clarify", ()))
        q = self.parameters
        p = q.acceptance_floor + (1.0 - q.acceptance_floor) * self.setting.p_help
        kind = "plain"
        reasons = set(steps) & set(heard.cannot) - self._explained
        if reasons:
            p += q.explain_bonus
            self._explained |= reasons
            kind = "explained"
        seconds = sum(self._task.steps[s].human_s for s in steps)
        concedes = (
            self._last_refused
            and bool(set(steps) & set(self._last_asked))
            and (len(steps) < len(self._last_asked) or seconds < self._last_seconds - 1e-9)
        )
        if concedes:
            p += q.split_bonus
            kind = "split" if kind == "plain" else "explained split"
        repeat = steps == self._last_asked and not reasons and not concedes
        self._repeats = self._repeats + 1 if repeat else 0
        moody = q.negative_annoyance if self.setting.mood is Mood.NEGATIVE else 1.0
        p -= q.annoyance * moody * self._repeats
        p -= q.refusal_memory * max(self._refused[s] for s in steps)
        accepted = bool(self._rng.random() < min(1.0, max(0.0, p)))
        self.answers.append((kind, accepted))
        refused_before = any(self._refused[s] for s in steps)
        self._last_asked, self._last_seconds, self._last_refused = steps, seconds, not accepted
        if accepted:
            self._repeats = 0
            return HumanTurn(self._say("accept", steps), commits=steps)
        for s in steps:
            self._refused[s] += 1
        key = "annoyed" if self._repeats else "reject_again" if refused_before else "reject"
        return HumanTurn(self._say(key, steps))

    # -- taking the initiative -------------------------------------------------------------

    def _initiative(self, waited: bool) -> float:
        if self.setting.initiative == 0.0:
            return 0.0
        q = self.parameters
        scale = q.initiative_floor + (1.0 - q.initiative_floor) * self.setting.p_help
        chance = (q.initiative + (q.waiting if waited else 0.0)) * scale
        if self.setting.mood is Mood.NEGATIVE:
            chance *= q.negative_initiative
        return min(1.0, chance)

    def _take_initiative(self, view: HumanView) -> HumanTurn:
        task, nxt = view.task, view.next_step
        if nxt >= len(task.steps):
            return HumanTurn()
        bundle = task.bundles[task.steps[nxt].abstract]
        rest = tuple(range(nxt, bundle.stop))
        helpful = self.setting.p_help
        weights = np.array([0.1 + helpful, 1.1 - helpful, 0.5 if len(rest) > 1 else 0.0])
        choice = int(self._rng.choice(3, p=weights / weights.sum()))
        if choice == 0:
            return HumanTurn(self._say("volunteer", rest), commits=rest)
        if choice == 1:
            return HumanTurn(self._say("request_robot", (nxt,), robot=(nxt,)))
        robot, human = rest[:-1], rest[-1:]
        return HumanTurn(self._say("propose_split", human, robot=robot), commits=human)

    # -- words ------------------------------------------------------------------------------

    def _say(
        self, key: str, steps: tuple[int, ...], *, robot: tuple[int, ...] = (), task: str = ""
    ) -> Utterance:
        assert self._task is not None
        act = _ACTS[key]
        text = word_line(
            self._task,
            key,
            steps,
            robot,
            phrases()[key][self.setting.mood.value],
            self._rng,
            phrasing=self.phrasing,
            mood=self.setting.mood,
            robot_said=self._robot_said,
            task_words=task,
        )
        return Utterance(Speaker.HUMAN, act, text, robot, steps if act in _GIVES else ())
