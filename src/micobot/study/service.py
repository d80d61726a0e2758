"""The participant's path and the experimenter's view, over the study database.

:class:`Study` is what the study server's routes and ``micobot study simulate`` both
call: enrol, consent, instructions, trial, questionnaire (per trial), preference, thank
you. Where a participant is lives in the database (their stage and trial position), so a
reload, another tab or a restarted server finds them where they were. Each move is a
compare-and-set on that stage: a request for a stage the participant is not at changes
nothing and says where they are.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import secrets
import threading
import time
from collections.abc import Mapping
from typing import Any

from micobot.errors import NotYourTurn, StudyError, WrongStage
from micobot.study.analysis import fell_back_summary
from micobot.study.design import LoadedDesign, assign, trial_seed
from micobot.study.store import AnswerRow, ParticipantRow, Stage, Status, Store, TrialRow
from micobot.study.trial import StudyTrial
from micobot.taskfile import load_task
from micobot.web.sessions import Phase, SessionSettings

_log = logging.getLogger(__name__)

CHOICES = ("first", "second")
"""The preference's answers: the robot of the first trial or of the second."""


class Study:
    """A running study: its design, database and the live trials.

    Args:
        loaded: The design (recorded in the database on first use).
        store: The database.
        settings: How live trials run (the operator gate is the design's); ``None`` for a
            study that only simulates.
    """

    def __init__(
        self, loaded: LoadedDesign, store: Store, settings: SessionSettings | None = None
    ) -> None:
        self.loaded, self.design, self.store = loaded, loaded.design, store
        store.ensure_design(self.design.name, self.design.version, loaded.sha256, loaded.text)
        self.settings = settings or SessionSettings()
        self._live: dict[int, StudyTrial] = {}
        self._lock = threading.Lock()

    # -- enrolment ------------------------------------------------------------------------

    def enroll(self, *, simulated: bool = False) -> ParticipantRow:
        """Enrol the next participant: their code, task and order of conditions."""

        def assignment(number: int) -> tuple[str, tuple[str, ...]]:
            a = assign(self.design, number)
            return a.task, a.conditions

        return self.store.add_participant(assignment, simulated=simulated)

    # -- the participant's path -----------------------------------------------------------

    def state(self, code: str) -> dict[str, Any]:
        """What the participant's page shows now (never the condition's name).

        Raises:
            UnknownParticipant: for a code no participant has.
        """
        p = self._settle(self.store.participant(code))
        task = load_task(p.task)
        out: dict[str, Any] = {
            "stage": p.stage,
            "position": p.position,
            "trials": self.design.trials,
            "task": {"title": task.title, "description": task.description},
        }
        stage = Stage(p.stage)
        if stage is Stage.CONSENT:
            out["consent"] = self.design.consent
        elif stage is Stage.INSTRUCTIONS:
            out["instructions"] = self.design.instructions_for(task)
        elif stage is Stage.TRIAL:
            trial = self._live_trial(p)
            out["trial"] = trial.participant_view(f"/api/p/{code}/frame.png")
        elif stage is Stage.QUESTIONNAIRE:
            out["questionnaire"] = [q.model_dump() for q in self.design.questionnaire]
        elif stage is Stage.PREFERENCE:
            out["preference"] = {"question": self.design.preference, "choices": list(CHOICES)}
        elif stage is Stage.DONE:
            out["completion_code"] = p.completion_code
            out["declined"] = p.status == Status.DECLINED.value
        return out

    def consent(self, code: str, agree: bool) -> dict[str, Any]:
        p = self.store.participant(code)
        if agree:
            self._move(p, Stage.CONSENT, Stage.INSTRUCTIONS, 1)
        else:
            self._move(p, Stage.CONSENT, Stage.DONE, 1, status=Status.DECLINED)
        return self.state(code)

    def begin_trial(self, code: str, position: int) -> None:
        """Leave trial ``position``'s instructions for the trial, and record it as begun
        (its episode starts when the participant's page next asks for :meth:`state`;
        ``simulate`` plays it with a simulated person instead)."""
        p = self.store.participant(code)
        self._move(p, Stage.INSTRUCTIONS, Stage.TRIAL, position)
        self._open(p, position)

    def say(self, code: str, text: str) -> dict[str, Any]:
        p = self._at(code, Stage.TRIAL)
        trial = self._live_trial(p)
        trial.last_used = time.monotonic()
        trial.say(text)
        return self.state(code)

    def frame(self, code: str) -> bytes:
        p = self._at(code, Stage.TRIAL)
        return self._live_trial(p).frame_png()[0]

    def answer(self, code: str, position: int, answers: Mapping[str, int]) -> dict[str, Any]:
        """Record trial ``position``'s questionnaire (every item, 1 to 5) in one transaction.

        Raises:
            WrongStage: when the participant is not at that questionnaire.
            StudyError: for a missing, unknown or out-of-range item.
        """
        p = self._at(code, Stage.QUESTIONNAIRE, position)
        ids = [q.id for q in self.design.questionnaire]
        missing = [i for i in ids if i not in answers]
        unknown = [k for k in answers if k not in ids]
        if missing or unknown:
            raise StudyError(
                f"answer every item once: missing {', '.join(missing) or 'none'}, "
                f"unknown {', '.join(unknown) or 'none'}"
            )
        for item, value in answers.items():
            if not 1 <= value <= 5:
                raise StudyError(f"{item}: answers are 1 to 5, got {value}")
        condition = p.order[position - 1]
        rows = [AnswerRow(item=i, value=int(answers[i]), condition=condition) for i in ids]
        last = position >= self.design.trials
        if last and self.design.preference is None:
            nxt, code_ = Stage.DONE, _completion_code()
        else:
            nxt, code_ = (Stage.PREFERENCE if last else Stage.INSTRUCTIONS), None
        self._answer_and_move(p, rows, position, Stage.QUESTIONNAIRE, nxt, code_)
        return self.state(code)

    def prefer(self, code: str, choice: str) -> dict[str, Any]:
        """Record the blind A/B preference and finish."""
        p = self._at(code, Stage.PREFERENCE)
        if choice not in CHOICES:
            raise StudyError(f"the preference is 'first' or 'second', got {choice!r}")
        condition = p.order[CHOICES.index(choice)]
        row = AnswerRow(item="preference", choice=choice, condition=condition)
        self._answer_and_move(p, [row], 0, Stage.PREFERENCE, Stage.DONE, _completion_code())
        return self.state(code)

    # -- the experimenter's view ----------------------------------------------------------

    def overview(self) -> dict[str, Any]:
        """Every participant's progress, and every physical action waiting at the gate."""
        trials: dict[int, list[TrialRow]] = {}
        for t in self.store.trials():
            trials.setdefault(t.participant_id, []).append(t)
        rows = []
        for p in self.store.participants():
            rows.append(
                {
                    "number": p.number,
                    "code": p.code,
                    "task": p.task,
                    "order": p.order,
                    "stage": p.stage,
                    "position": p.position,
                    "status": _status(p),
                    "simulated": p.simulated,
                    "updated_at": p.updated_at.isoformat(),
                    "trials": [
                        {
                            "position": t.position,
                            "condition": t.condition,
                            "status": t.status,
                            "success": t.success,
                            "steps_completed": t.steps_completed,
                            "steps_total": t.steps_total,
                            # the model failed and a part ran offline: not its condition
                            "fell_back": bool(t.summary)
                            and fell_back_summary(json.loads(t.summary or "{}")),
                        }
                        for t in trials.get(p.id, [])
                    ],
                }
            )
        with self._lock:
            live = list(self._live.values())
        gates = []
        for trial in live:
            snap = trial.snapshot()
            if snap["phase"] == Phase.CONFIRM.value and snap["pending"]:
                gates.append({"trial": trial.trial_id, **snap["pending"], "turn": snap["turn"]})
        return {"design": self.design.name, "participants": rows, "gates": gates}

    def gate(self, trial_id: int, allow: bool) -> dict[str, Any]:
        """The experimenter lets a pending physical action run, or blocks it.

        Raises:
            NotYourTurn: when that trial has no action waiting.
        """
        with self._lock:
            trial = self._live.get(trial_id)
        if trial is None:
            raise NotYourTurn(f"trial {trial_id} is not running: nothing waits at its gate")
        trial.confirm(allow)
        return self.overview()

    def close(self) -> None:
        """End every live trial's worker (its record stays; it resumes on the next visit)."""
        with self._lock:
            live = list(self._live.values())
            self._live.clear()
        for trial in live:
            trial.close("server stopped")

    def sweep(self) -> None:
        """Let go of live trials unused for longer than the TTL (they resume on demand)."""
        limit = time.monotonic() - self.settings.ttl_s
        with self._lock:
            old = [t for t in self._live.values() if t.last_used < limit or not t.alive]
            for t in old:
                del self._live[t.trial_id]
        for t in old:
            t.close("idle")

    # -- helpers --------------------------------------------------------------------------

    def _open(self, p: ParticipantRow, position: int) -> TrialRow:
        condition = self.design.condition(p.order[position - 1])
        return self.store.open_trial(
            p.id,
            position,
            condition=condition.name,
            method=condition.method,
            engine=condition.engine,
            task=p.task,
            seed=trial_seed(self.design, p.number, position),
        )

    def _live_trial(self, p: ParticipantRow) -> StudyTrial:
        row = self.store.trial(p.id, p.position) or self._open(p, p.position)
        with self._lock:
            trial = self._live.get(row.id)
            # not yet started (another request is starting it) or still running: share it
            if trial is not None and (trial.alive or trial.phase is not Phase.FINISHED):
                return trial
            condition = self.design.condition(row.condition)
            settings = dataclasses.replace(  # the server's settings, the condition's engines
                self.settings,
                confirm_physical=self.design.operator_gate,
                engines=condition.engines,
            )
            trial = StudyTrial(
                self.store,
                row.id,
                load_task(row.task),
                row.seed,
                settings,
                time.monotonic(),
                method=row.method,
                replay=self.store.inputs(row.id),
                stored_events=[e.text for e in self.store.events(row.id)],
            )
            self._live[row.id] = trial
        trial.start()  # replays what was recorded, then waits for the person
        return trial

    def _settle(self, p: ParticipantRow) -> ParticipantRow:
        """Move a participant whose trial has ended on to its questionnaire."""
        if p.stage != Stage.TRIAL.value:
            return p
        row = self.store.trial(p.id, p.position)
        if row is not None and row.status == Status.COMPLETE.value:
            self.store.move(
                p.id,
                expect=(p.stage, p.position),
                stage=Stage.QUESTIONNAIRE,
                position=p.position,
            )
            with self._lock:
                trial = self._live.pop(row.id, None)
            if trial is not None:
                trial.close("finished")
            return self.store.participant(p.code)
        return p

    def _at(self, code: str, stage: Stage, position: int | None = None) -> ParticipantRow:
        p = self._settle(self.store.participant(code))
        if p.stage != stage.value or (position is not None and p.position != position):
            raise WrongStage(
                f"you are at the {p.stage} stage of trial {p.position}, not {stage.value}"
                + (f" of trial {position}" if position is not None else "")
                + ": reload the page"
            )
        return p

    def _move(
        self,
        p: ParticipantRow,
        expect: Stage,
        stage: Stage,
        position: int,
        *,
        status: Status | None = None,
    ) -> None:
        here = (expect.value, position)
        if not self.store.move(p.id, expect=here, stage=stage, position=position, status=status):
            raise WrongStage(
                f"you are at the {p.stage} stage of trial {p.position}, not {expect.value}"
                f" of trial {position}: reload the page"
            )

    def _answer_and_move(
        self,
        p: ParticipantRow,
        rows: list[AnswerRow],
        position: int,
        expect: Stage,
        stage: Stage,
        completion: str | None,
    ) -> None:
        next_position = p.position + 1 if stage is Stage.INSTRUCTIONS else p.position
        status = Status.COMPLETE if stage is Stage.DONE else None
        moved = self.store.answer_and_move(
            p.id,
            rows,
            position,
            expect=(expect.value, p.position),
            stage=stage,
            next_position=next_position,
            status=status,
            completion_code=completion,
        )
        if not moved:
            raise WrongStage("these answers were recorded already: reload the page")


def _completion_code() -> str:
    return secrets.token_hex(4).upper()


def _status(p: ParticipantRow) -> str:
    if p.status == Status.ACTIVE.value:
        return "incomplete" if p.stage != Stage.DONE.value else "complete"
    return p.status
