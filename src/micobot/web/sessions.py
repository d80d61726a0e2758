"""Browser sessions: each person's episode in its own worker thread, with a TTL and a cap.

The episode loop (:func:`~micobot.sim.runner.run_episode`) is synchronous and asks the
human for a line each turn. A :class:`Session` runs it in a worker thread whose human is
a :class:`~micobot.person.TerminalHuman` reading from the session's inbox: a request
hands over the person's line (or a confirm-or-block answer for ``--confirm-physical``) and
waits until the robot needs the person again or the episode ends. Whose move it is is the
session's :class:`Phase`. Ending a session puts a quit signal in the inbox, so that the
blocked worker raises :class:`~micobot.person.QuitChat` and exits.
"""

from __future__ import annotations

import dataclasses
import io
import json
import logging
import queue
import secrets
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import IO, Any

from PIL import Image

from micobot.agent import Agent
from micobot.engines import Engine, EngineChoice, Engines
from micobot.errors import NotYourTurn, SessionsFull, UnknownSession
from micobot.interaction import Event, Termination
from micobot.llm.settings import LLMSettings
from micobot.methods import RobotOptions, build
from micobot.person import QuitChat, TerminalHuman, plan_progress
from micobot.program.trust import program_runner
from micobot.recording import McapRecorder
from micobot.remote import LinkSettings, RemoteRobot
from micobot.sim.collaboration import Collaboration
from micobot.sim.humans import HumanProfile
from micobot.sim.layout import layout_task
from micobot.sim.picture import Picture
from micobot.sim.runner import run_episode
from micobot.task import Step, Task
from micobot.world import World, WorldState

_log = logging.getLogger(__name__)

MAX_CHARS = 500
"""The longest line a person may send."""


class Phase(StrEnum):
    """Whose move it is in a session."""

    ROBOT = "robot"  # the worker is playing the robot's move
    YOUR_TURN = "your_turn"  # waiting for the person's line (or silence)
    CONFIRM = "confirm"  # waiting for the person to confirm or block a physical action
    FINISHED = "finished"  # the episode ended (success, termination, quit or expiry)


@dataclass(frozen=True)
class SessionSettings:
    """How the server runs sessions (set by ``micobot serve``'s flags).

    Attributes:
        confirm_physical: Each physical robot action waits for the person's confirm or
            block (the operator gate).
        ttl_s: A session unused this long is ended and forgotten.
        max_sessions: Sessions held at once; one more is refused until one ends.
        log_dir: Each session's JSONL log is written here.
        turn_timeout_s: How long a request waits for the robot's move before it returns
            the state so far (the page then polls).
        picture_width: The apartment picture's width in pixels (at least 640).
        qr: The robot's Q-function (see :func:`micobot.robotq.robot_q`).
        engines: Which engine understands the person, words the robot's lines and
            estimates p_H. The meta-planner is always the offline one here, so that nothing
            a visitor types can steer the code the sandbox runs.
        llm: The language model's settings, when a part uses it.
        mcap_dir: Each session is also recorded here as MCAP (``None``: not recorded;
            docs/robot.md).
        robot_url: A robot driver's address: each session's physical steps and the robot's
            lines go to it, one connection a session (``None``: the simulator's skills).
        robot_deadline_s: Seconds a robot step may take (``None``: the task's timeout).
    """

    confirm_physical: bool = False
    ttl_s: float = 900.0
    max_sessions: int = 8
    log_dir: Path = Path("serve-logs")
    turn_timeout_s: float = 30.0
    picture_width: int = 640  # the page shows it about 580 px wide: its text stays legible
    qr: str = "default"
    engines: EngineChoice = field(default_factory=EngineChoice)
    llm: LLMSettings | None = None
    mcap_dir: Path | None = None
    robot_url: str | None = None
    robot_deadline_s: float | None = None

    def __post_init__(self) -> None:
        if self.engines.meta is not Engine.OFFLINE:
            raise ValueError("the browser demo keeps the meta-planner offline (see docs/web.md)")


_QUIT = None  # the inbox's quit signal
_STOPPED = {
    "quit": "you ended it",
    "ended": "you ended it",
    "expired": "it was left unused too long and expired",
    "server stopped": "the server stopped",
    "error": "an error stopped it",
}


class Session:
    """One person's episode with the robot, played in a worker thread.

    Args:
        session_id: The session's secret id.
        task: The task.
        seed: The episode's seed (the robot's luck).
        settings: The server's settings.
        now: The creation time on the store's clock.
        method: The robot, by its name in :data:`micobot.methods.METHODS` (the study
            server plays each condition's).
    """

    def __init__(
        self,
        session_id: str,
        task: Task,
        seed: int,
        settings: SessionSettings,
        now: float,
        *,
        method: str = "micobot",
    ) -> None:
        self.id, self.task, self.seed, self.settings = session_id, task, seed, settings
        self.last_used = now
        self.phase = Phase.ROBOT
        self.ended: str | None = None  # why the episode stopped early
        self.summary: dict[str, Any] | None = None
        self.error: str | None = None
        self._changed = threading.Condition()
        self._inbox: queue.Queue[str | None] = queue.Queue()
        self._transcript: list[dict[str, Any]] = []
        self._p_help: list[dict[str, float]] = []
        self._plan: list[dict[str, Any]] = []
        self._pending: dict[str, Any] | None = None
        self._frame = b""
        self._frame_version = 0
        self._drawn: WorldState | None = None
        self._seen = 0

        layout = layout_task(task)
        self._robot: RemoteRobot | None = None
        if settings.robot_url is not None:  # first: a driver that is not there costs nothing
            link = LinkSettings(deadline_s=settings.robot_deadline_s)
            self._robot = RemoteRobot(settings.robot_url, task, link)
            self._robot.connect()
        # The meta-planner is always the offline one here (SessionSettings): its own
        # programs run in process, and the sandbox's worker starts only if one is not.
        self._runner = program_runner(offline_meta=True)
        self._engines = Engines(settings.engines, settings.llm)
        options = RobotOptions(
            qr=settings.qr,
            confirm=self._confirm if settings.confirm_physical else None,
            offline_meta=True,
            robot=self._robot,
        )
        setup = build(
            method,
            task,
            HumanProfile(),
            options=options,
            engines=self._engines,
            runner=self._runner,
        )
        self._policy = setup.policy
        self._human = TerminalHuman(
            self._read_line, self._note, self._state_text, max_chars=MAX_CHARS, narrate=False
        )
        self._sim = Collaboration(task, layout, self._human, robot=setup.robot)
        self._picture = Picture(task, layout, settings.picture_width, human="you")
        self._world = World(task)
        self._legend: list[dict[str, Any]] = []
        self.log_path = settings.log_dir / (
            f"{time.strftime('%Y%m%d-%H%M%S')}-{task.name}-{secrets.token_hex(4)}.jsonl"
        )
        self._thread = threading.Thread(
            target=self._play, name=f"micobot-session-{self.log_path.stem}", daemon=True
        )

    # -- the request side ---------------------------------------------------------------

    def start(self) -> None:
        """Start the episode and wait until the robot first needs the person."""
        self._thread.start()
        self._await_person()

    def say(self, text: str) -> None:
        """Hand over the person's line (``""`` is silence) and wait for the robot's move.

        Raises:
            NotYourTurn: when the session is not waiting for a line.
        """
        self._hand_over(Phase.YOUR_TURN, text, "a line")

    def confirm(self, allow: bool) -> None:
        """Let the pending physical action run (``allow``) or block it; wait for the robot.

        Raises:
            NotYourTurn: when no physical action is waiting for confirmation.
        """
        self._hand_over(Phase.CONFIRM, "confirm" if allow else "block", "a confirm or block")

    def cancel(self) -> None:
        """Stop the robot's physical step in flight (the operator's stop on the page).

        Raises:
            NotYourTurn: when the session has no robot, or the robot is not acting.
        """
        with self._changed:
            acting = self.phase is Phase.ROBOT
        if self._robot is None or not acting:
            raise NotYourTurn("there is no robot step in flight to cancel")
        self._robot.cancel("cancelled by the operator (web page)")
        self._await_person()

    def close(self, reason: str = "ended") -> None:
        """End the episode (if it is still going) and its worker thread, and free the sandbox."""
        with self._changed:
            if self.phase is not Phase.FINISHED and self.ended is None:
                self.ended = reason
        self._inbox.put(_QUIT)
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=10.0)  # the worker closes its sandbox as it exits

    @property
    def alive(self) -> bool:
        """Whether the worker thread is still running."""
        return self._thread.is_alive()

    def frame_png(self) -> tuple[bytes, int]:
        """The latest picture (PNG bytes) and its version (it grows when the picture changes)."""
        with self._changed:
            return self._frame, self._frame_version

    def snapshot(self) -> dict[str, Any]:
        """Everything the page shows, as plain JSON-ready data."""
        with self._changed:
            return {
                "session": self.id,
                "task": {"name": self.task.name, "title": self.task.title},
                "phase": self.phase.value,
                "turn": self._sim.turn,
                "transcript": list(self._transcript),
                "frame": f"/api/sessions/{self.id}/frame.png?v={self._frame_version}",
                "frame_version": self._frame_version,
                "plan": list(self._plan),
                "p_help": list(self._p_help),
                "pending": self._pending,
                "finished": self.phase is Phase.FINISHED,
                "ended": self.ended,
                "summary": self.summary,
                "ending": self._ending(),
                "legend": list(self._legend),
                "error": self.error,
                "log": self.log_path.name,
            }

    def _ending(self) -> str | None:
        """How the episode ended, in words (``None`` while it goes on)."""
        if self.summary is not None:
            return Termination(self.summary["termination"]).words
        return _STOPPED.get(self.ended or "", self.ended)

    def _hand_over(self, phase: Phase, item: str, what: str) -> None:
        with self._changed:
            if self.phase is not phase:
                raise NotYourTurn(f"the session is not waiting for {what}: it is {self._waiting()}")
            self.phase = Phase.ROBOT
            self._pending = None
            self._inbox.put(item)
        self._await_person()

    def _await_person(self) -> None:
        with self._changed:
            self._changed.wait_for(
                lambda: self.phase is not Phase.ROBOT, timeout=self.settings.turn_timeout_s
            )

    def _waiting(self) -> str:
        return {
            Phase.ROBOT: "the robot's move",
            Phase.YOUR_TURN: "waiting for your line",
            Phase.CONFIRM: "waiting for a confirm or block",
            Phase.FINISHED: "finished: reset to start again",
        }[self.phase]

    # -- the worker side ----------------------------------------------------------------

    def _play(self) -> None:
        handle: IO[str] | None = None
        recorder: McapRecorder | None = None
        try:
            self.log_path.parent.mkdir(parents=True, exist_ok=True)
            handle = self.log_path.open("a", encoding="utf-8")
            if self.settings.mcap_dir is not None:
                recorder = McapRecorder(
                    self.settings.mcap_dir / f"{self.log_path.stem}.mcap",
                    self.task,
                    frame=self._picture.frame,
                )
                if self._robot is not None:
                    self._robot.tap = recorder.protocol
            result = run_episode(
                self._sim,
                self._policy,
                self.seed,
                log=handle,
                meter=self._engines.meter,
                recorder=recorder,
            )
            summary = dict(result.summary)
            with self._changed:
                self.summary = summary
        except QuitChat:
            if handle is not None:
                json.dump({"ended": self.ended or "quit"}, handle)
                handle.write("\n")
        except Exception as exc:  # the page must hear about it; the server must go on
            _log.exception("session %s failed", self.log_path.stem)
            with self._changed:
                self.error = f"{type(exc).__name__}: {exc}"
        finally:
            if handle is not None:
                handle.close()
            if self._robot is not None:
                self._robot.close()
            if recorder is not None:
                recorder.close()
            self._runner.close()
            self._sync()
            with self._changed:
                if self.summary is None and self.ended is None:
                    self.ended = "quit" if self.error is None else "error"
                self.phase = Phase.FINISHED
                self._changed.notify_all()

    def _wait_for(self, phase: Phase) -> str:
        """Publish the state, say whose move it is, and block until the person answers."""
        self._sync()
        with self._changed:
            self.phase = phase
            self._changed.notify_all()
        item = self._inbox.get()
        if item is None:  # _QUIT
            raise QuitChat
        return item

    def _read_line(self, prompt: str) -> str:
        return self._wait_for(Phase.YOUR_TURN)

    def _confirm(self, step: Step) -> bool:
        with self._changed:
            self._pending = {
                "step": step.number,
                "primitive": str(step.primitive),
                "words": self._step_words(step.index),
            }
        return self._wait_for(Phase.CONFIRM) == "confirm"

    def _note(self, line: str) -> None:
        with self._changed:
            self._transcript.append(
                {"speaker": "system", "kind": "note", "text": line, "turn": self._sim.turn}
            )

    def _state_text(self) -> str:
        # The page shows the plan beside the dialog: /state says where, and p_H, not the plan.
        p_help = self._policy.report().p_help
        estimate = f"{p_help:.2f}" if p_help is not None else "not estimated yet"
        return (
            "The plan is on the right (who does each step, what is done); "
            f"the robot's estimate that you help when asked (p_H) is {estimate}."
        )

    def _sync(self) -> None:
        """Copy what happened since the last sync into the page's plain data (worker side)."""
        sim = self._sim
        events = [self._event(e) for e in sim.events[self._seen :]]
        self._seen = len(sim.events)
        report = self._policy.report()
        rows = plan_progress(self.task, tuple(sim.done_by), sim.next_step, report)
        plan = [
            {
                "index": r.index,
                "number": r.number,
                "abstract": r.abstract,
                "abstract_name": r.abstract_name,
                "primitive": r.primitive,
                "words": self._step_words(r.index),
                "state": r.state.value,
                "agent": r.agent.value if r.agent else None,
                "by": None if r.agent is None else "you" if r.agent is Agent.HUMAN else "robot",
                "next": r.next,
            }
            for r in rows
        ]
        frame, legend = None, self._legend
        if sim.state != self._drawn:
            self._drawn = sim.state
            buffer = io.BytesIO()
            Image.fromarray(self._picture.frame(sim.state)).save(buffer, format="PNG")
            frame = buffer.getvalue()
            legend = [dataclasses.asdict(m) for m in self._picture.legend(sim.state)]
        p_help = report.p_help if report.p_help is not None else 0.5
        with self._changed:
            self._transcript.extend(events)
            self._plan = plan
            if self._p_help and self._p_help[-1]["turn"] == sim.turn:
                self._p_help[-1]["p_help"] = p_help
            else:
                self._p_help.append({"turn": sim.turn, "p_help": p_help})
            if frame is not None:
                self._frame, self._frame_version = frame, self._frame_version + 1
                self._legend = legend

    def _step_words(self, index: int) -> str:
        """A step in plain words (``bring the bowl to the coffee table``), as `tasks show`."""
        step = self.task.steps[index]
        return self._world.skill(step.primitive).describe(step.primitive.args)

    def _event(self, event: Event) -> dict[str, Any]:
        out = event.to_json()
        if event.step is not None:
            out["words"] = self._step_words(event.step)
        return out


class SessionStore:
    """The live sessions, by id: created with a cap, forgotten after a TTL.

    Args:
        settings: How sessions run.
        clock: Seconds on a monotonic clock (a test passes its own).
    """

    def __init__(
        self, settings: SessionSettings, *, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self.settings, self.clock = settings, clock
        self._sessions: dict[str, Session] = {}
        self._lock = threading.Lock()

    def __len__(self) -> int:
        with self._lock:
            return len(self._sessions)

    def create(self, task: Task, seed: int) -> Session:
        """Start a session of ``task`` and wait for the robot's first move.

        Raises:
            SessionsFull: when ``max_sessions`` sessions are held.
        """
        self.sweep()
        session_id = secrets.token_urlsafe(24)
        with self._lock:
            if len(self._sessions) >= self.settings.max_sessions:
                raise SessionsFull(
                    f"the demo is full ({self.settings.max_sessions} sessions); "
                    "try again in a few minutes"
                )
            session = Session(session_id, task, seed, self.settings, self.clock())
            self._sessions[session_id] = session
        session.start()
        return session

    def get(self, session_id: str) -> Session:
        """The session with this id, marked as used now.

        Raises:
            UnknownSession: when there is none (never made, ended or expired).
        """
        self.sweep()
        with self._lock:
            session = self._sessions.get(session_id)
            if session is None:
                raise UnknownSession(
                    "no such session (it may have expired): start a new one with POST /api/sessions"
                )
            session.last_used = self.clock()
            return session

    def end(self, session_id: str) -> None:
        """End a session and forget it.

        Raises:
            UnknownSession: when there is none.
        """
        with self._lock:
            session = self._sessions.pop(session_id, None)
        if session is None:
            raise UnknownSession("no such session (it may have expired or ended already)")
        session.close("ended")

    def sweep(self) -> list[str]:
        """End and forget every session unused for longer than the TTL; return their ids."""
        now = self.clock()
        with self._lock:
            old = [s for s in self._sessions.values() if now - s.last_used > self.settings.ttl_s]
            for s in old:
                del self._sessions[s.id]
        for s in old:
            s.close("expired")
        return [s.id for s in old]

    def close_all(self) -> None:
        """End every session (the server is stopping)."""
        with self._lock:
            sessions = list(self._sessions.values())
            self._sessions.clear()
        for s in sessions:
            s.close("server stopped")
