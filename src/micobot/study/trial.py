"""A live trial: the demo's browser session, written to the study database as it goes.

:class:`StudyTrial` is a :class:`~micobot.web.sessions.Session` (the same worker thread,
phases and operator gate) that records every input when it arrives (the participant's
line, the experimenter's gate decision) and every event of the episode each time the robot
waits for the person, each in its own transaction. Made again from the database after a
reload or a restart, it replays the recorded inputs into a fresh episode with the trial's
seed and then waits for the person where they left off. With the offline engines the replay
is the same episode; the events it produces again are checked against the stored ones, and
a difference (an LLM engine answering differently) is logged and counted, never written
over the record.
"""

from __future__ import annotations

import logging
import secrets
from collections import deque
from typing import Any

from micobot.study.store import InputRow, Store
from micobot.task import Step, Task
from micobot.web.sessions import MAX_CHARS, Phase, Session, SessionSettings

_log = logging.getLogger(__name__)

PARTICIPANT_KEYS = ("phase", "turn", "transcript", "plan", "pending", "finished")
"""What a participant's page is shown of a session (no p_H, no usage counters, no log
name: nothing that could tell the conditions apart other than the robot's behaviour)."""


class StudyTrial(Session):
    """One participant's trial, recorded as it goes (see the module docstring).

    Args:
        store: The study database.
        trial_id: The trial's row.
        task: The task.
        seed: The trial's seed.
        settings: How the session runs (``confirm_physical`` is the operator gate).
        now: The creation time on the store's clock.
        method: The condition's method.
        replay: The inputs recorded so far, in order.
        stored_events: The texts of the events recorded so far, in order.
    """

    def __init__(
        self,
        store: Store,
        trial_id: int,
        task: Task,
        seed: int,
        settings: SessionSettings,
        now: float,
        *,
        method: str,
        replay: list[InputRow],
        stored_events: list[str],
    ) -> None:
        self._store, self.trial_id = store, trial_id
        self._replay = deque((r.kind, r.value) for r in replay)
        self._next_seq = len(replay)
        self._stored = stored_events
        self._written = 0  # events of this episode seen by _record
        self.diverged = 0  # replayed events that differ from the record
        self.recorded = False
        super().__init__(secrets.token_urlsafe(24), task, seed, settings, now, method=method)

    @property
    def replaying(self) -> bool:
        return bool(self._replay)

    def say(self, text: str) -> None:
        # A line starting with "/" would be a terminal command of TerminalHuman (/quit
        # ends the episode): participants only talk.
        super().say(text.strip().lstrip("/")[:MAX_CHARS])

    def participant_view(self, frame_url: str) -> dict[str, Any]:
        """The session's state as a participant may see it."""
        full = self.snapshot()
        view = {key: full[key] for key in PARTICIPANT_KEYS}
        view["frame"] = f"{frame_url}?v={full['frame_version']}"
        view["waiting_for_experimenter"] = full["phase"] == Phase.CONFIRM.value
        summary = full["summary"] or {}
        view["outcome"] = (
            {k: summary.get(k) for k in ("success", "steps_completed", "steps_total")}
            if summary
            else None
        )
        view["failed"] = full["error"] is not None
        return view

    # -- the worker side ----------------------------------------------------------------

    def _read_line(self, prompt: str) -> str:
        if self._replay:
            kind, value = self._replay.popleft()
            if kind == "line":
                return value
            _log.warning("trial %s: replay expected a gate decision, not a line", self.trial_id)
            self.diverged += 1
        line = super()._read_line(prompt)
        self._input("line", line, "participant")
        return line

    def _confirm(self, step: Step) -> bool:
        if self._replay:
            kind, value = self._replay.popleft()
            if kind == "gate":
                return value == "approve"
            _log.warning("trial %s: replay expected a line, not a gate decision", self.trial_id)
            self.diverged += 1
        allowed = super()._confirm(step)
        self._input("gate", "approve" if allowed else "block", "experimenter")
        return allowed

    def _input(self, kind: str, value: str, by: str) -> None:
        self._store.add_input(self.trial_id, self._next_seq, kind, value, by)
        self._next_seq += 1

    def _sync(self) -> None:
        try:
            self._record()
        except Exception:
            _log.exception("trial %s: cannot write to the study database", self.trial_id)
            if self.summary is None and self.error is None and self.ended is None:
                raise  # mid-episode: the episode stops (never goes on unrecorded) and says why
        super()._sync()

    def _record(self) -> None:
        events = self._sim.events
        first = self._written
        new = [e.to_json() for e in events[first:]]
        self._written = len(events)
        fresh_from = max(first, len(self._stored))
        for i, event in enumerate(new[: fresh_from - first], start=first):
            if event["text"] != self._stored[i]:
                self.diverged += 1
                _log.warning(
                    "trial %s: replayed event %d differs from the record", self.trial_id, i
                )
        self._store.add_events(self.trial_id, fresh_from, new[fresh_from - first :])
        if self.recorded:
            return
        if self.summary is not None:
            self._store.finish_trial(self.trial_id, self.summary)
            self.recorded = True
        elif self.error is not None:
            self._store.finish_trial(self.trial_id, None, error=self.error)
            self.recorded = True
