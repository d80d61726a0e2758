"""Simulated participants: the whole path, played by the simulated people (``micobot.people``).

Each participant is enrolled, consents, reads the instructions and plays every trial
through :class:`~micobot.study.service.Study`, the same state machine the server's routes
call, so the database ends up shaped exactly as a real study's. A trial is an episode
between the condition's robot (``micobot.methods.build``) and a person of the design's
family (``micobot.people.make_person``) with the participant's hidden helpfulness and
mood, the same in both of their trials (within-subject). Every line the person says, every
gate decision (a simulated experimenter who approves every action) and every event is
written as it happens, as in a live trial.

**The questionnaire answers are a model of our own**, :func:`likert_answers`: each item is
a fixed function of what happened in the trial (success, share of steps completed, the
share the person did, repeated requests) plus Gaussian noise, rounded into 1..5; the
preference goes to the trial with the higher sum. The simulated people do not rate robots;
this model is fitted to nothing, and its numbers say nothing about real people. It exists
so that ``study analyze`` can be tried end to end.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from micobot.engines import Engine, Engines
from micobot.interaction import Event, Observation, RobotAction
from micobot.llm.settings import LLMSettings
from micobot.methods import RobotOptions, build
from micobot.people import make_person
from micobot.program.sandbox import Sandbox
from micobot.program.trust import program_runner
from micobot.sim.collaboration import Collaboration
from micobot.sim.humans import HumanProfile, Mood
from micobot.sim.layout import layout_task
from micobot.sim.runner import run_episode
from micobot.study.analysis import fell_back_summary
from micobot.study.design import Design
from micobot.study.service import CHOICES, Study
from micobot.study.store import Stage
from micobot.task import Step
from micobot.taskfile import load_task

SIMULATED_OPERATOR = "simulated"


@dataclass(frozen=True)
class Simulated:
    """What ``simulate`` did."""

    participants: int
    trials: int
    seconds: float
    fell_back: int = 0  # trials whose language model failed (excluded from the analysis)


def participant_setting(design: Design, number: int) -> HumanProfile:
    """Participant ``number``'s hidden helpfulness and mood (seeded by the design)."""
    rng = np.random.default_rng([design.seed, number, 7])
    low, high = design.simulation.p_help
    p_help = float(rng.uniform(low, high))
    negative = bool(rng.random() < design.simulation.negative_mood)
    return HumanProfile(p_help=p_help, mood=Mood.NEGATIVE if negative else Mood.POSITIVE)


def likert_answers(
    summary: dict[str, Any], item_ids: list[str], rng: np.random.Generator
) -> dict[str, int]:
    """The answer model (see the module docstring): each item from the trial's outcome.

    ``satisfaction``: success and completion, less for having done most of the work;
    ``communication``: completion and the share of requests agreed after negotiation;
    ``help_amount``: highest when the person did about a third of the steps;
    ``limitations``: success and completion, less for repeated requests. Other items take
    the satisfaction formula. Noise: standard deviation 0.7.
    """
    success = 1.0 if summary["success"] else 0.0
    done = summary["steps_completed"] / max(1, summary["steps_total"])
    share = float(summary["human_share"])
    agreed = summary.get("acceptance_after_negotiation")
    agreed = 0.5 if agreed is None else float(agreed)
    repeats = min(3, int(summary.get("repeat_requests", 0)))
    base = {
        "satisfaction": 1 + 4 * (0.45 * success + 0.35 * done + 0.2 * (1 - share)),
        "communication": 1 + 4 * (0.6 * done + 0.4 * agreed),
        "help_amount": 5 - 6 * abs(share - 1 / 3),
        "limitations": 1 + 4 * (0.5 * success + 0.5 * done) - 0.5 * repeats,
    }
    out = {}
    for item in item_ids:
        mean = base.get(item, base["satisfaction"])
        out[item] = int(np.clip(round(mean + rng.normal(0.0, 0.7)), 1, 5))
    return out


def simulate(
    study: Study,
    participants: int,
    *,
    llm: LLMSettings | None = None,
    on_participant: Callable[[int], None] | None = None,
) -> Simulated:
    """Enrol ``participants`` simulated participants and play each one's whole path."""
    started = time.perf_counter()
    design = study.design
    sandbox = Sandbox()
    trials = fell_back = 0
    try:
        for _ in range(participants):
            p = study.enroll(simulated=True)
            setting = participant_setting(design, p.number)
            rng = np.random.default_rng([design.seed, p.number, 11])
            study.consent(p.code, True)
            sums: list[int] = []
            for position in range(1, design.trials + 1):
                study.begin_trial(p.code, position)
                summary = _play(study, p.code, position, setting, sandbox, llm)
                trials += 1
                fell_back += fell_back_summary(summary)
                ids = [q.id for q in design.questionnaire]
                answers = likert_answers(summary, ids, rng)
                sums.append(sum(answers.values()))
                study.answer(p.code, position, answers)
            if study.store.participant(p.code).stage == Stage.PREFERENCE.value:
                best = [i for i, s in enumerate(sums) if s == max(sums)]
                study.prefer(p.code, CHOICES[int(rng.choice(best))])
            if on_participant is not None:
                on_participant(p.number)
    finally:
        sandbox.close()
    return Simulated(participants, trials, time.perf_counter() - started, fell_back)


def _play(
    study: Study,
    code: str,
    position: int,
    setting: HumanProfile,
    sandbox: Sandbox,
    llm: LLMSettings | None,
) -> dict[str, Any]:
    """Play a participant's trial with a simulated person, recording as it goes."""
    store, design = study.store, study.design
    p = store.participant(code)
    row = store.trial(p.id, position)
    assert row is not None, "begin_trial opens the trial"
    condition = design.condition(row.condition)
    task = load_task(row.task)
    engines = Engines(condition.engines, llm if condition.needs_llm else None)
    seq = [0]

    def record(kind: str, value: str) -> None:
        store.add_input(row.id, seq[0], kind, value, SIMULATED_OPERATOR)
        seq[0] += 1

    def approve(step: Step) -> bool:
        record("gate", "approve")
        return True

    options = RobotOptions(qr=study.settings.qr, confirm=approve if design.operator_gate else None)
    runner = program_runner(sandbox, offline_meta=engines.choice.meta is Engine.OFFLINE)
    setup = build(condition.method, task, setting, options=options, engines=engines, runner=runner)
    person = make_person(design.simulation.people, setup.profile, phrasing=engines.human_phrasing())
    world = Collaboration(task, layout_task(task), person, robot=setup.robot)
    written = [0]

    def on_turn(observation: Observation, action: RobotAction | None, events: list[Event]) -> None:
        for event in events:  # the person's lines are the trial's inputs
            if event.speaker.value == "human" and event.kind.value == "say":
                record("line", event.text)
        store.add_events(row.id, written[0], [e.to_json() for e in events])
        written[0] += len(events)

    try:
        result = run_episode(world, setup.policy, row.seed, on_turn=on_turn, meter=engines.meter)
    except Exception as exc:  # recorded as a failed trial; the study goes on
        store.finish_trial(row.id, None, error=f"{type(exc).__name__}: {exc}")
        raise
    store.finish_trial(row.id, result.summary)
    study.state(code)  # settles the participant onto the questionnaire
    return result.summary
