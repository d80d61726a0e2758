"""The reference robot driver: the simulated apartment behind the robot protocol.

Description:
    A WebSocket server (the ``websockets`` library, asyncio) that plays a robot for
    ``micobot run --robot``: each connection is one episode in a fresh copy of the task's
    apartment. It executes the plan steps it is sent with the task's capability table
    (success drawn with the step's probability, seconds from its own straight-line
    odometry, not the brain's grid), reports what changed, and can be made to misbehave
    the ways real robots do: latency, extra failures, a hang, a dropped connection, and a
    person who does a step on their own (which it reports in a ``world`` message).
    ``micobot robot sim`` runs it as its own process.

Observation (what it reports):
    ``outcome.changed``: where the robot ends, the objects and states the step changed.
    ``world``: the steps it saw the person do, with where they and the objects ended.

Action (what it takes):
    ``execute`` of the plan's next step (an earlier step it was not told about was done by
    the person elsewhere: it catches its apartment up in plan order), ``cancel``, ``say``
    (printed), ``heartbeat``.

Termination:
    The connection ends the episode; the server runs until it is stopped (SIGINT/SIGTERM).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from websockets.asyncio.server import ServerConnection, serve
from websockets.exceptions import ConnectionClosed

from micobot import protocol
from micobot.agent import Agent
from micobot.errors import PreconditionError, ProtocolError
from micobot.task import Task
from micobot.world import World, WorldState


@dataclass(frozen=True)
class DriverSettings:
    """How the simulated robot behaves (its misbehaviour is off by default).

    Attributes:
        latency_s: Real seconds added before each outcome.
        fail_rate: An extra chance that a step the robot can do fails anyway.
        hang_steps: 1-based steps whose first attempt hangs (until cancelled).
        hang_s: How long a hang lasts, in real seconds.
        drop_after: Drop each connection on its this-many-th ``execute`` (mid-step).
        person_does: 1-based steps the apartment's person does as soon as they are next.
        heartbeat_s: Seconds between heartbeats.
        seed: The first episode's seed (each connection after it adds one).
        person_says: What the apartment's person answers, through the robot's microphone
            (a ``heard`` message), to each question the robot says (``None``: nothing).
    """

    latency_s: float = 0.0
    fail_rate: float = 0.0
    hang_steps: tuple[int, ...] = ()
    hang_s: float = 10.0
    drop_after: int | None = None
    person_does: tuple[int, ...] = ()
    heartbeat_s: float = 1.0
    seed: int = 0
    person_says: str | None = None

    def __post_init__(self) -> None:
        if self.latency_s < 0 or self.hang_s < 0:
            raise ValueError("latency and hang seconds must not be negative")
        if not 0.0 <= self.fail_rate <= 1.0:
            raise ValueError(f"fail_rate must be in [0, 1], got {self.fail_rate}")
        if not self.heartbeat_s > 0:
            raise ValueError("heartbeat_s must be positive")
        if self.drop_after is not None and self.drop_after < 1:
            raise ValueError("drop_after counts execute messages: 1 or more")


class _Apartment:
    """One episode's apartment, robot and person, as the driver sees them."""

    def __init__(self, task: Task, settings: DriverSettings, seed: int) -> None:
        self.task, self.settings = task, settings
        self.world = World(task)
        self.state: WorldState = self.world.initial_state()
        self.done: set[int] = set()  # 0-based steps done in this apartment
        self.rng = np.random.default_rng(seed)
        self.hung: set[int] = set()

    def catch_up(self, index: int) -> None:
        """Steps before ``index`` were done by someone (plan order): the person, here."""
        for i in range(index):
            if i not in self.done:
                self._apply(i, Agent.HUMAN)

    def _apply(self, index: int, agent: Agent) -> protocol.Seen:
        step = self.task.steps[index]
        before = self.state
        with contextlib.suppress(PreconditionError):  # a step ours says cannot be: skip it
            self.state = self.world.apply(before, step.primitive, agent, step=step)
        self.done.add(index)
        return self._changes(before, self.state)

    def _changes(self, before: WorldState, after: WorldState) -> protocol.Seen:
        moved = {o: w for o, w in after.locations.items() if before.locations.get(o) != w}
        flips = tuple(
            protocol.Flag(entity=e, state=s, value=(e, s) in after.flags)
            for e, s in sorted(before.flags ^ after.flags)
        )
        return protocol.Seen(robot=after.robot, human=after.human, objects=moved, flags=flips)

    def attempt(self, index: int) -> tuple[bool, float, protocol.Seen]:
        """The robot's attempt at step ``index``: success, seconds, what it saw change."""
        step = self.task.steps[index]
        route = self.world.route(self.state, step.primitive)
        metres, here = 0.0, self.state.robot
        for site in route:
            metres += self.world.distance(here, site)
            here = site
        drive = metres / self.task.robot_speed_m_s
        p = step.robot.success * (1.0 - self.settings.fail_rate)
        if self.rng.random() < p:
            return True, drive + step.robot.duration_s, self._apply(index, Agent.ROBOT)
        before = self.state
        self.state = before.with_agent(Agent.ROBOT, route[0])
        return False, self.task.timeout_s, self._changes(before, self.state)


class SimDriver:
    """The simulated robot, served over the protocol.

    Args:
        task: The task whose apartment it simulates.
        settings: Latency, failures and the rest.
        say: Where it prints what it does (one line each; tests read them).
    """

    def __init__(
        self,
        task: Task,
        settings: DriverSettings | None = None,
        *,
        say: Callable[[str], None] | None = None,
    ) -> None:
        self.task, self.settings = task, settings or DriverSettings()
        self._print = say or (lambda line: print(line, flush=True))
        self._episodes = 0

    async def serve_forever(
        self, host: str, port: int, *, ready: Callable[[int], None] | None = None
    ) -> None:
        """Listen until SIGINT or SIGTERM; ``ready`` is called with the bound port."""
        loop = asyncio.get_running_loop()
        stop: asyncio.Future[None] = loop.create_future()

        def stopping() -> None:
            if not stop.done():
                stop.set_result(None)

        for sig in (signal.SIGINT, signal.SIGTERM):
            with contextlib.suppress(NotImplementedError, RuntimeError):
                loop.add_signal_handler(sig, stopping)
        async with serve(self._session, host, port, ping_interval=None, compression=None) as server:
            bound = next(iter(server.sockets)).getsockname()[1]
            if ready is not None:
                ready(bound)
            await stop

    async def _session(self, ws: ServerConnection) -> None:
        seed = self.settings.seed + self._episodes
        self._episodes += 1
        flat = _Apartment(self.task, self.settings, seed)
        try:
            hello = protocol.parse(await asyncio.wait_for(ws.recv(), timeout=10.0))
        except (ProtocolError, TimeoutError, ConnectionClosed) as exc:
            self._print(f"refused a connection: {exc}")
            await ws.close(1002, "say hello first (docs/robot.md)")
            return
        if not isinstance(hello, protocol.Hello) or hello.role != "brain":
            await ws.close(1002, "say hello first (docs/robot.md)")
            return
        if hello.task is not None and hello.task != self.task.name:
            self._print(f"refused a brain for task {hello.task}")
            await ws.close(1008, f"this driver simulates {self.task.name}, not {hello.task}")
            return
        name = f"micobot robot sim ({self.task.name})"
        await self._send(ws, protocol.Hello(role="driver", name=name))
        self._print(f"episode {self._episodes}: brain connected (seed {seed})")
        # at least as often as the brain beats, so that it never takes us for lost
        beats = asyncio.create_task(
            self._beat(ws, min(self.settings.heartbeat_s, hello.heartbeat_s))
        )
        action: tuple[str, asyncio.Task[None]] | None = None
        executes = 0
        try:
            if 1 in self.settings.person_does:
                await self._person(ws, flat, 0)
            async for text in ws:
                try:
                    message = protocol.parse(text)
                except ProtocolError as exc:
                    self._print(f"bad message: {exc}")
                    continue
                if isinstance(message, protocol.Execute):
                    executes += 1
                    self._print(f"execute {message.id}: step {message.step} {message.text}")
                    drop = self.settings.drop_after
                    if drop is not None and executes >= drop:
                        self._print(f"dropping the connection (execute {executes})")
                        ws.transport.abort()
                        return
                    job = asyncio.create_task(self._execute(ws, flat, message))
                    action = (message.id, job)
                elif isinstance(message, protocol.Cancel):
                    if action is not None and action[0] == message.id and not action[1].done():
                        self._print(f"cancel {message.id}: {message.reason}")
                        action[1].cancel()
                elif isinstance(message, protocol.Say):
                    self._print(f"say: {message.text}")
                    answer = self.settings.person_says
                    if answer is not None and "?" in message.text:
                        self._print(f"heard: {answer}")
                        await self._send(ws, protocol.Heard(text=answer, confidence=1.0))
        except ConnectionClosed:
            pass
        finally:
            beats.cancel()
            if action is not None:
                action[1].cancel()
            self._print(f"episode {self._episodes}: brain gone")

    async def _execute(
        self, ws: ServerConnection, flat: _Apartment, call: protocol.Execute
    ) -> None:
        index = call.step - 1
        outcome: protocol.Outcome
        try:
            if not 0 <= index < len(self.task.steps):
                raise ValueError(f"{self.task.name} has no step {call.step}")
            planned = self.task.steps[index].primitive
            asked = (call.primitive.skill, call.primitive.args)
            if asked != (planned.skill, planned.args):
                raise ValueError(f"step {call.step} is {planned}, not {call.text}")
            if index in flat.done:
                raise ValueError(f"step {call.step} is already done")
            flat.catch_up(index)
            await self._send(ws, protocol.Progress(id=call.id, fraction=0.0, note="started"))
            if call.step in self.settings.hang_steps and index not in flat.hung:
                flat.hung.add(index)
                self._print(f"hanging on step {call.step} for {self.settings.hang_s:g} s")
                await asyncio.sleep(self.settings.hang_s)
            if self.settings.latency_s:
                await asyncio.sleep(self.settings.latency_s)
            ok, seconds, changed = flat.attempt(index)
            following = index + 1
            if ok and following + 1 in self.settings.person_does and following not in flat.done:
                await self._person(ws, flat, following)  # seen before the robot reports
            status = "success" if ok else "failure"
            outcome = protocol.Outcome(
                id=call.id, status=status, seconds=round(seconds, 3), changed=changed
            )
        except asyncio.CancelledError:
            outcome = protocol.Outcome(
                id=call.id, status="cancelled", seconds=0.0, note="cancelled"
            )
            self._print(f"outcome {call.id}: cancelled")
            with contextlib.suppress(ConnectionClosed):
                await self._send(ws, outcome)
            return
        except ValueError as exc:
            outcome = protocol.Outcome(id=call.id, status="failure", seconds=0.0, note=str(exc))
        self._print(f"outcome {call.id}: {outcome.status} {outcome.note}".rstrip())
        with contextlib.suppress(ConnectionClosed):
            await self._send(ws, outcome)

    async def _person(self, ws: ServerConnection, flat: _Apartment, index: int) -> None:
        flat.catch_up(index)
        seen = flat._apply(index, Agent.HUMAN)
        self._print(f"world: the person did step {index + 1}")
        report = protocol.World(
            human=seen.human, objects=seen.objects, flags=seen.flags, done_by_human=(index + 1,)
        )
        await self._send(ws, report)

    async def _beat(self, ws: ServerConnection, every_s: float) -> None:
        with contextlib.suppress(ConnectionClosed):
            while True:
                await self._send(ws, protocol.Heartbeat(t=round(time.time(), 3)))
                await asyncio.sleep(max(every_s, 0.01))

    @staticmethod
    async def _send(ws: ServerConnection, message: protocol._Message) -> None:
        await ws.send(protocol.dump(message))


def run_driver(task: Task, host: str, port: int, settings: DriverSettings) -> None:
    """Serve the simulated robot until stopped; prints the address once it listens."""

    def ready(bound: int) -> None:
        print(json.dumps({"listening": f"ws://{host}:{bound}", "task": task.name}), flush=True)

    driver = SimDriver(task, settings)
    with contextlib.suppress(KeyboardInterrupt):
        asyncio.run(driver.serve_forever(host, port, ready=ready))
    sys.stdout.flush()
