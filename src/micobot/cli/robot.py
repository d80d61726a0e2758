"""`micobot robot`: the reference driver (`robot sim`) and the protocol's schema; and the
`--robot` and `--mcap` options that `run`, `chat` and `serve` share (docs/robot.md)."""

from __future__ import annotations

import json
import select
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from micobot.cli.common import app, fail, load

if TYPE_CHECKING:
    from micobot.executors import Voice
    from micobot.recording import McapRecorder
    from micobot.remote import RemoteRobot
    from micobot.task import Task

robot_app = typer.Typer(help="Put micobot on a robot: the reference driver, the protocol.")
app.add_typer(robot_app, name="robot")

_PANEL = "Robot and recording (docs/robot.md)"
RobotOption = Annotated[
    str | None,
    typer.Option(
        "--robot",
        help="A robot driver's address, ws://HOST:PORT: physical steps and speech go to it.",
        rich_help_panel=_PANEL,
    ),
]
RobotDeadlineOption = Annotated[
    float | None,
    typer.Option(
        "--robot-deadline",
        min=0.001,
        help="Seconds a physical step may take before it is cancelled (default: the task's "
        "timeout_s).",
        rich_help_panel=_PANEL,
    ),
]
McapOption = Annotated[
    Path | None,
    typer.Option(
        "--mcap",
        help="Record the episode as MCAP (Foxglove's schemas) to this file.",
        rich_help_panel=_PANEL,
    ),
]


ListenOption = Annotated[
    float | None,
    typer.Option(
        "--listen-s",
        min=0.01,
        help="With --robot: each turn, wait this many seconds for speech heard on the robot "
        "or a typed line, then take silence (default: wait for a typed line or speech).",
        rich_help_panel=_PANEL,
    ),
]


def listener(
    voice: Voice, echo: Callable[[str], None], wait_s: float | None
) -> Callable[[str], str]:
    """A person's line from the robot's microphone (``heard``) or the terminal, whichever
    comes first; silence after ``wait_s`` seconds, ``/quit`` at the end of input."""

    def read(prompt: str) -> str:
        sys.stdout.write(prompt)
        sys.stdout.flush()
        until = time.monotonic() + wait_s if wait_s is not None else None
        while True:
            heard = voice.heard()
            if heard:
                text = " ".join(heard)
                echo(f"(heard on the robot) {text}")
                return text
            if until is not None and time.monotonic() >= until:
                echo("(silence)")
                return ""
            ready, _, _ = select.select([sys.stdin], [], [], 0.05)
            if ready:
                line = sys.stdin.readline()
                return line.rstrip("\n") if line else "/quit"

    return read


def connect_robot(
    url: str, task: Task, deadline_s: float | None, recorder: McapRecorder | None
) -> RemoteRobot:
    """The robot at ``url``, connected (exits with a clear error when it cannot be)."""
    from micobot.errors import MicobotError
    from micobot.remote import LinkSettings, RemoteRobot

    tap = recorder.protocol if recorder is not None else None
    try:
        robot = RemoteRobot(url, task, LinkSettings(deadline_s=deadline_s), tap=tap)
        robot.connect()
    except MicobotError as exc:
        if recorder is not None:
            recorder.close()  # a whole (empty) recording, not a torn one
        raise fail(exc) from None
    return robot


def open_mcap(
    path: Path, task: Task, *, method: str, robot: str | None, frames: bool = True
) -> McapRecorder:
    """A recorder writing ``path`` (exits with a clear error when it cannot be written)."""
    from micobot.recording import McapRecorder

    frame = None
    if frames:
        from micobot.sim.layout import layout_task
        from micobot.sim.render import Renderer
        from micobot.world import World

        frame = Renderer(World(task), layout_task(task), 16).frame
    try:
        return McapRecorder(path, task, frame=frame, method=method, robot=robot)
    except OSError as exc:
        message = f"cannot write {path}: {exc.strerror}"
        raise typer.BadParameter(message, param_hint="--mcap") from None


def _steps(values: list[int] | None, hint: str, n: int) -> tuple[int, ...]:
    for v in values or ():
        if not 1 <= v <= n:
            raise typer.BadParameter(f"the task has steps 1 to {n}, got {v}", param_hint=hint)
    return tuple(values or ())


@robot_app.command("sim")
def sim(
    port: Annotated[int, typer.Option(min=0, max=65535, help="The port (0: any free one).")],
    task: Annotated[
        str, typer.Option("--task", "-t", help="A built-in task name or a task file.")
    ] = "pour_package",
    host: Annotated[str, typer.Option(help="The address to listen on.")] = "127.0.0.1",
    seed: Annotated[int, typer.Option(min=0, help="The first episode's seed.")] = 0,
    latency: Annotated[
        float, typer.Option(min=0.0, help="Real seconds added before each outcome.")
    ] = 0.0,
    fail_rate: Annotated[
        float,
        typer.Option(min=0.0, max=1.0, help="Extra chance that a step the robot can do fails."),
    ] = 0.0,
    hang_step: Annotated[
        list[int] | None,
        typer.Option(help="A step (1-based) whose first attempt hangs; repeatable."),
    ] = None,
    hang_s: Annotated[float, typer.Option(min=0.0, help="How long a hang lasts (seconds).")] = 10.0,
    drop_after: Annotated[
        int | None,
        typer.Option(min=1, help="Drop each connection on its N-th execute message (mid-step)."),
    ] = None,
    person_does: Annotated[
        list[int] | None,
        typer.Option(
            help="A step (1-based) the apartment's person does on their own as soon as it is "
            "next, reported in a world message; repeatable."
        ),
    ] = None,
    heartbeat: Annotated[float, typer.Option(min=0.01, help="Seconds between heartbeats.")] = 1.0,
    person_says: Annotated[
        str | None,
        typer.Option(
            help="What the apartment's person answers each question the robot says, through "
            "the robot's microphone (a heard message)."
        ),
    ] = None,
) -> None:
    """The reference robot driver: the simulated apartment behind the robot protocol.

    Prints one JSON line with its address when it listens, then one line per thing it
    does; runs until Ctrl-C or SIGTERM.
    """
    from micobot.sim.driver import DriverSettings, run_driver

    the_task = load(task)
    n = len(the_task.steps)
    settings = DriverSettings(
        latency_s=latency,
        fail_rate=fail_rate,
        hang_steps=_steps(hang_step, "--hang-step", n),
        hang_s=hang_s,
        drop_after=drop_after,
        person_does=_steps(person_does, "--person-does", n),
        heartbeat_s=heartbeat,
        seed=seed,
        person_says=person_says,
    )
    try:
        run_driver(the_task, host, port, settings)
    except OSError as exc:
        raise typer.BadParameter(f"cannot listen on {host}:{port}: {exc.strerror}") from None


@robot_app.command("schema")
def schema() -> None:
    """Print the robot protocol's JSON Schema (the one in docs/robot.md)."""
    from micobot.protocol import json_schema

    typer.echo(json.dumps(json_schema(), indent=2))
