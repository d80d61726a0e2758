"""L3 on a real robot: a physical executor that drives a robot's driver over the protocol.

:class:`RemoteRobot` meets :class:`~micobot.executors.PhysicalExecutor` (and perceives,
speaks and can be cancelled: :class:`~micobot.executors.WorldSensor`,
:class:`~micobot.executors.Voice`, :class:`~micobot.executors.Cancellable`), so the
episode loop is the simulator's, unchanged. Behind it a WebSocket (the ``websockets``
library's threaded client) carries :mod:`micobot.protocol` to a driver in another process:
``micobot robot sim`` or a robot's own (``docs/robot.md``).

The call is asynchronous underneath: a receiver thread takes every message as it comes
(``world`` and ``heard`` at any time, ``progress`` and ``outcome`` of the action in flight)
and a heartbeat thread sends heartbeats and watches for the driver's. ``execute`` waits on
the action's answer with a deadline, and sends ``cancel`` when the deadline passes, when
the operator cancels (:meth:`RemoteRobot.cancel`, from any thread; Ctrl-C at the terminal)
or never, and a lost driver is an outcome (:attr:`~micobot.executors.Status.LOST`), never
an exception out of the episode: the episode ends (``robot_lost``) and its log is whole.
"""

from __future__ import annotations

import contextlib
import itertools
import queue
import signal
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from websockets.exceptions import ConnectionClosed, WebSocketException
from websockets.sync.client import ClientConnection, connect

from micobot import protocol
from micobot.errors import ProtocolError, RobotLinkError
from micobot.executors import Outcome, Status, WorldReport
from micobot.task import Step, Task
from micobot.world import World

Tap = Callable[[str, str], None]
"""Called with ``("sent" | "received" | "fault", JSON text)`` for every message (a
recorder's hook; it runs on the sender's or the receiver thread)."""


@dataclass(frozen=True)
class LinkSettings:
    """How the brain holds the link to a driver.

    Attributes:
        deadline_s: Seconds an ``execute`` may take before it is cancelled (``None``: the
            task's ``timeout_s``, the time Q_R counts a failed attempt at).
        heartbeat_s: Seconds between heartbeats.
        lost_after_s: Seconds without a message from the driver before it is lost.
        connect_timeout_s: Seconds to connect and exchange ``hello``.
        cancel_grace_s: Seconds to wait for the driver's answer to ``cancel``.
    """

    deadline_s: float | None = None
    heartbeat_s: float = 1.0
    lost_after_s: float = 5.0
    connect_timeout_s: float = 5.0
    cancel_grace_s: float = 1.0

    def __post_init__(self) -> None:
        for name in ("heartbeat_s", "lost_after_s", "connect_timeout_s", "cancel_grace_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.deadline_s is not None and not self.deadline_s > 0:
            raise ValueError(f"deadline_s must be positive, got {self.deadline_s}")
        if self.lost_after_s <= self.heartbeat_s:
            raise ValueError("lost_after_s must be longer than heartbeat_s")


_LOST = object()  # the receiver's last word in the reply queue


class RemoteRobot:
    """A robot's driver over the protocol, as a physical executor.

    Args:
        url: The driver's WebSocket address, ``ws://HOST:PORT``.
        task: The task (names in the driver's reports are checked against it).
        settings: Deadlines and heartbeats.
        tap: Sees every message sent and received (an MCAP recorder's hook).

    Raises:
        RobotLinkError: from :meth:`connect`, when the driver cannot be reached or refuses.
    """

    def __init__(
        self,
        url: str,
        task: Task,
        settings: LinkSettings | None = None,
        *,
        tap: Tap | None = None,
    ) -> None:
        if not url.startswith(("ws://", "wss://")):
            raise RobotLinkError(f"'{url}' is not a WebSocket address: write ws://HOST:PORT")
        self.url, self.task, self.settings = url, task, settings or LinkSettings()
        self.tap = tap
        self._world = World(task)
        self._lock = threading.Lock()
        self._ids = itertools.count(1)
        self.driver_name = ""
        self.timeouts = 0
        self.faults: list[str] = []
        self._fresh()

    def _fresh(self) -> None:
        """The state of a link not yet connected."""
        self._ws: ClientConnection | None = None
        self._stack = contextlib.ExitStack()
        self._replies: queue.Queue[object] = queue.Queue()
        self._pending = _Merge()
        self._heard: list[str] = []
        self._cancel_reason: str | None = None
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._last_seen = time.monotonic()
        self._used = False  # an execute was sent on this connection
        self.lost: str | None = None

    # -- the link -----------------------------------------------------------------------

    def connect(self) -> None:
        """Connect and exchange ``hello``; start the receiver and heartbeat threads."""
        if self._ws is not None:
            return
        s = self.settings
        try:
            # no proxy (a robot is on the local network) and no compression (latency)
            ws = self._stack.enter_context(
                connect(
                    self.url,
                    open_timeout=s.connect_timeout_s,
                    ping_interval=None,
                    proxy=None,
                    compression=None,
                )
            )
        except (OSError, WebSocketException, TimeoutError) as exc:
            raise RobotLinkError(
                f"cannot reach the robot driver at {self.url}: {exc}; start one "
                "(`micobot robot sim --port PORT`) or check the address"
            ) from None
        hello = protocol.Hello(
            role="brain", name="micobot", task=self.task.name, heartbeat_s=s.heartbeat_s
        )
        try:
            self._send_on(ws, hello)
            text = ws.recv(timeout=s.connect_timeout_s)
            answer = protocol.parse(text)
            self._tap("received", str(text))
        except (ConnectionClosed, TimeoutError, ProtocolError) as exc:
            ws.close()
            raise RobotLinkError(
                f"the robot driver at {self.url} did not say hello: {exc}"
            ) from None
        if not isinstance(answer, protocol.Hello) or answer.role != "driver":
            ws.close()
            raise RobotLinkError(
                f"the robot driver at {self.url} answered hello with {answer.type}"
            )
        self.driver_name = answer.name
        self._ws = ws
        self._last_seen = time.monotonic()
        for target in (self._receive, self._beat):
            thread = threading.Thread(target=target, name=f"robot-{target.__name__}", daemon=True)
            thread.start()
            self._threads.append(thread)

    def close(self) -> None:
        """Close the link and stop its threads (safe to call twice)."""
        self._stop.set()
        if self._ws is not None:
            self._ws.close()
        self._stack.close()
        for thread in self._threads:
            thread.join(timeout=2.0)
        self._threads.clear()

    def __enter__(self) -> RemoteRobot:
        self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- PhysicalExecutor ---------------------------------------------------------------

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode: connect, or connect again after an episode or a loss (one
        connection is one episode for the driver)."""
        self.timeouts = 0
        if self._ws is not None and (self._used or self.lost is not None):
            self.close()
            self._fresh()
        self.connect()

    def execute(self, step: Step, travel_s: float) -> Outcome:
        """Send ``execute`` and wait for its ``outcome``, its deadline, a cancel or a loss."""
        if self.lost is not None:
            return Outcome(Status.LOST, 0.0, note=f"robot driver lost: {self.lost}")
        deadline = self.settings.deadline_s or self.task.timeout_s
        call = protocol.Execute(
            id=str(next(self._ids)),
            step=step.number,
            primitive=protocol.PrimitiveCall(skill=step.primitive.skill, args=step.primitive.args),
            text=str(step.primitive),
            travel_s=round(travel_s, 3),
            expected_s=round(travel_s + step.robot.duration_s, 3),
            deadline_s=deadline,
        )
        with self._lock:
            self._cancel_reason = None
        self._used = True
        with self._ctrl_c_cancels():  # before sending: the step runs from then on
            start = time.monotonic()
            if not self._send(call):
                return Outcome(Status.LOST, 0.0, note=f"robot driver lost: {self.lost}")
            return self._await(call, start, deadline)

    @contextlib.contextmanager
    def _ctrl_c_cancels(self) -> Iterator[None]:
        """While a step runs, Ctrl-C at the terminal is the operator's stop for it (in the
        main thread only, where Python handles signals)."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return

        def stop(signum: int, frame: object) -> None:
            self.cancel("cancelled by the operator (Ctrl-C)")

        previous = signal.signal(signal.SIGINT, stop)
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, previous)

    def _await(self, call: protocol.Execute, start: float, deadline: float) -> Outcome:
        stopping: tuple[Status, str, float] | None = None  # (status, why, when) once cancelled
        while True:
            now = time.monotonic()
            if stopping is None:
                reason = self._cancel_requested()
                if reason is not None:
                    stopping = (Status.CANCELLED, reason, now)
                elif now - start >= deadline:
                    self.timeouts += 1
                    stopping = (Status.TIMEOUT, f"timed out after {deadline:g} s", now)
                if stopping is not None:
                    self._send(protocol.Cancel(id=call.id, reason=stopping[1]))
            elif now - stopping[2] >= self.settings.cancel_grace_s:
                return Outcome(
                    stopping[0], now - start, note=f"{stopping[1]}; the driver did not answer"
                )
            try:
                reply = self._replies.get(timeout=0.05)
            except queue.Empty:
                continue
            if reply is _LOST:
                return Outcome(
                    Status.LOST, time.monotonic() - start, note=f"robot driver lost: {self.lost}"
                )
            if not isinstance(reply, protocol.Outcome) or reply.id != call.id:
                continue  # progress (recorded by the tap), or a late answer to an older call
            changed = self._checked(reply.changed) if reply.changed is not None else None
            if stopping is not None:
                return Outcome(stopping[0], time.monotonic() - start, changed, stopping[1])
            status = {
                "success": Status.SUCCESS,
                "failure": Status.FAILURE,
                "cancelled": Status.CANCELLED,
            }[reply.status]
            return Outcome(status, reply.seconds, changed, reply.note)

    # -- WorldSensor, Voice, Cancellable --------------------------------------------------

    def perceive(self) -> WorldReport | None:
        with self._lock:
            merged, self._pending = self._pending, _Merge()
        return merged.report() if merged.any else None

    def say(self, text: str, act: str | None = None) -> None:
        self._send(protocol.Say(text=text[:2000], act=act))

    def heard(self) -> list[str]:
        with self._lock:
            lines, self._heard = self._heard, []
        return lines

    def _cancel_requested(self) -> str | None:
        with self._lock:
            return self._cancel_reason

    def cancel(self, reason: str = "cancelled by the operator") -> None:
        with self._lock:
            self._cancel_reason = reason

    # -- threads ------------------------------------------------------------------------

    def _receive(self) -> None:
        ws = self._ws
        assert ws is not None
        try:
            for text in ws:
                self._last_seen = time.monotonic()
                try:
                    message = protocol.parse(text)
                except ProtocolError as exc:
                    self._fault(f"{exc} (in {str(text)[:200]!r})")
                    continue
                self._tap("received", str(text))
                if isinstance(message, protocol.Outcome | protocol.Progress):
                    self._replies.put(message)
                elif isinstance(message, protocol.World):
                    checked = self._checked(message)
                    with self._lock:
                        self._pending.add(checked)
                elif isinstance(message, protocol.Heard):
                    with self._lock:
                        self._heard.append(message.text)
                elif not isinstance(message, protocol.Heartbeat | protocol.Hello):
                    self._fault(f"a driver does not send {message.type}")
            self._lose("the driver closed the connection")
        except ConnectionClosed as exc:
            self._lose(f"connection closed ({exc})")
        except Exception as exc:  # the link must end as a loss, whatever broke it
            self._lose(f"{type(exc).__name__}: {exc}")

    def _beat(self) -> None:
        s = self.settings
        while not self._stop.wait(s.heartbeat_s):
            if self.lost is not None:
                return
            if time.monotonic() - self._last_seen > s.lost_after_s:
                self._lose(f"no message for {s.lost_after_s:g} s (heartbeats stopped)")
                if self._ws is not None:
                    self._ws.close()
                return
            self._send(protocol.Heartbeat(t=round(time.time(), 3)))

    def _lose(self, reason: str) -> None:
        if self.lost is None and not self._stop.is_set():
            self.lost = reason
            self._fault(f"robot driver lost: {reason}")
        self._replies.put(_LOST)

    # -- helpers ------------------------------------------------------------------------

    def _send(self, message: protocol._Message) -> bool:
        ws = self._ws
        if ws is None or self.lost is not None:
            return False
        try:
            self._send_on(ws, message)
        except (ConnectionClosed, OSError) as exc:
            self._lose(f"cannot send ({exc})")
            return False
        return True

    def _send_on(self, ws: ClientConnection, message: protocol._Message) -> None:
        text = protocol.dump(message)
        ws.send(text)
        self._tap("sent", text)

    def _tap(self, direction: str, text: str) -> None:
        if self.tap is not None:
            self.tap(direction, text)

    def _fault(self, what: str) -> None:
        self.faults.append(what)
        self._tap("fault", what)

    def _checked(self, seen: protocol.Seen) -> WorldReport:
        """The report in the task's terms; names the task does not know are dropped, and
        each is recorded as a fault (a driver for another task, or a typo)."""
        w = self._world
        things = w.objects | w.furniture
        sites = set(w.sites)
        bad: list[str] = []

        def site(name: str | None, what: str) -> str | None:
            if name is not None and name not in sites:
                bad.append(f"{what} '{name}' is not a site of {self.task.name}")
                return None
            return name

        locations = {}
        for obj, where in seen.objects.items():
            if obj in w.objects and where in things:
                locations[obj] = where
            else:
                bad.append(f"objects.{obj} = '{where}' names no object/place of the task")
        flags = {}
        for f in seen.flags:
            if f.entity in things:
                flags[(f.entity, f.state)] = f.value
            else:
                bad.append(f"flags: '{f.entity}' is not in the task")
        n = len(self.task.steps)
        done = tuple(s - 1 for s in seen.done_by_human if s <= n)
        bad.extend(f"done_by_human: the task has no step {s}" for s in seen.done_by_human if s > n)
        robot, human = site(seen.robot, "robot"), site(seen.human, "human")
        for problem in bad:
            self._fault(f"driver report: {problem}")
        return WorldReport(robot, human, locations, flags, done)


class _Merge:
    """Reports received since the brain last looked, later ones over earlier ones."""

    def __init__(self) -> None:
        self.robot: str | None = None
        self.human: str | None = None
        self.locations: dict[str, str] = {}
        self.flags: dict[tuple[str, str], bool] = {}
        self.done: list[int] = []
        self.any = False

    def add(self, r: WorldReport) -> None:
        self.any = True
        self.robot = r.robot or self.robot
        self.human = r.human or self.human
        self.locations.update(r.locations)
        self.flags.update(r.flags)
        self.done.extend(s for s in r.done_by_human if s not in self.done)

    def report(self) -> WorldReport:
        return WorldReport(
            self.robot, self.human, dict(self.locations), dict(self.flags), tuple(self.done)
        )
