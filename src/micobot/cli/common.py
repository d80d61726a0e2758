"""What every command shares: the app, consoles, common options, the engines from flags,
loading tasks, and the episode helpers."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape

from micobot.errors import MicobotError
from micobot.task import Task
from micobot.taskfile import load_task

app = typer.Typer(
    name="micobot",
    help="A robot and a person share a household task by talking it over (MICoBot).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
tasks_app = typer.Typer(help="List, show and check tasks.", invoke_without_command=True)
app.add_typer(tasks_app, name="tasks")

console = Console(highlight=False)
err_console = Console(stderr=True, highlight=False)

QrOption = Annotated[
    str,
    typer.Option(
        "--qr",
        help="The robot's Q: default (the model shipped with a built-in task, else the prior), "
        "prior (the capability table) or a folder from `micobot train-qr`.",
    ),
]
TaskOption = Annotated[
    str, typer.Option("--task", "-t", help="A built-in task name or the path of a task file.")
]
_PANEL = "Language engines (docs/llm.md)"
EngineOption = Annotated[
    str,
    typer.Option(help="offline or llm: the engine of every language part.", rich_help_panel=_PANEL),
]


def _part(flag: str, what: str) -> Any:
    return typer.Option(
        flag, help=f"offline or llm: {what} (default: --engine).", rich_help_panel=_PANEL
    )


MetaOption = Annotated[str | None, _part("--meta-planner", "the meta-planner")]
NluOption = Annotated[str | None, _part("--nlu", "understanding the person")]
NlgOption = Annotated[str | None, _part("--nlg", "the robot's words")]
EstimatorOption = Annotated[str | None, _part("--p-help-estimator", "the p_H estimator")]
HumanEngineOption = Annotated[str | None, _part("--human-engine", "the simulated person's words")]
LlmConfigOption = Annotated[
    Path | None,
    typer.Option(help="A YAML file of LLM settings (docs/llm.md).", rich_help_panel=_PANEL),
]
LlmUrlOption = Annotated[
    str | None,
    typer.Option(
        help="The OpenAI-compatible server (env MICOBOT_LLM_BASE_URL).", rich_help_panel=_PANEL
    ),
]
LlmModelOption = Annotated[
    str | None, typer.Option(help="The model (env MICOBOT_LLM_MODEL).", rich_help_panel=_PANEL)
]
LlmTimeoutOption = Annotated[
    float | None,
    typer.Option(help="Seconds per request (default 30).", rich_help_panel=_PANEL),
]
LlmCacheOption = Annotated[
    Path | None,
    typer.Option(
        help="A folder for the response cache (bench: DIR/llm-cache by default).",
        rich_help_panel=_PANEL,
    ),
]


def engines_from_flags(
    engine: str,
    parts: tuple[str | None, str | None, str | None, str | None, str | None] = (None,) * 5,
    llm: tuple[Path | None, str | None, str | None, float | None, Path | None] = (None,) * 5,
    *,
    need_llm: bool = False,
) -> Any:
    """The language engines the flags ask for (settings only when a model is used).

    Args:
        engine: ``--engine``.
        parts: ``--meta-planner``, ``--nlu``, ``--nlg``, ``--p-help-estimator``,
            ``--human-engine`` (``None``: as ``--engine``).
        llm: ``--llm-config``, ``--llm-base-url``, ``--llm-model``, ``--llm-timeout``,
            ``--llm-cache``.
        need_llm: Load the settings even if no part uses the model (``--method llm``).
    """
    from micobot.engines import PARTS, EngineChoice, Engines
    from micobot.llm.settings import load_settings

    try:
        choice = EngineChoice.of(engine, **dict(zip(PARTS, parts, strict=True)))
    except ValueError as exc:
        raise typer.BadParameter(str(exc)) from None
    settings = None
    if choice.uses_llm or need_llm:
        config, base_url, model, timeout, cache = llm
        overrides = {"base_url": base_url, "model": model, "timeout_s": timeout, "cache_dir": cache}
        try:
            settings = load_settings(overrides, config=config)
        except MicobotError as exc:
            raise fail(exc) from None
    return Engines(choice, settings)


def print_usage(summary: dict[str, Any]) -> None:
    if (
        not summary.get("llm_calls")
        and not summary.get("llm_cached")
        and not summary.get("llm_failures")
    ):
        return
    fallbacks = summary.get("llm_fallbacks") or {}
    console.print(
        f"LLM: {summary['llm_calls']} calls ({summary.get('llm_cached', 0)} cached), "
        f"{summary['llm_tokens']} tokens, {summary.get('llm_seconds', 0):.1f} s; "
        f"{summary.get('llm_failures', 0)} failed requests, "
        f"{summary.get('llm_invalid', 0)} invalid answers; fall-backs: "
        + (", ".join(f"{k} {v}" for k, v in fallbacks.items()) or "none")
    )


def fail(exc: MicobotError) -> typer.Exit:
    err_console.print(f"[bold red]error:[/] {escape(str(exc))}", soft_wrap=True)
    return typer.Exit(2)


def load(spec: str) -> Task:
    try:
        return load_task(spec)
    except MicobotError as exc:
        raise fail(exc) from None


def print_event(event: Any) -> None:
    who = "[green]robot[/]" if event.speaker.value == "robot" else "[blue]human[/]"
    if event.kind == "say":
        console.print(f"{who} [dim]({escape(event.act or '')})[/] {escape(event.text)}")
    elif event.kind == "do":
        console.print(f"{who} [dim]does[/] step {event.step + 1}: {escape(event.text)}")
    elif event.kind == "blocked":
        console.print(f"{who} [yellow]blocked by the operator[/]: {escape(event.text)}")
    else:
        console.print(f"{who} [red]fails[/] {escape(event.text)}")


def operator_gate(task: Task) -> Any:
    """The simulator's skills behind the operator's confirm-or-block prompt."""
    from micobot.executors import OperatorGate
    from micobot.sim.collaboration import SimulatedSkills

    def ask_operator(step: Any) -> bool:
        question = f"operator: let the robot do step {step.number}, {step.primitive}?"
        return typer.confirm(question, default=True)

    return OperatorGate(SimulatedSkills(task), ask_operator)


def open_log(path: Path) -> Any:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        return path.open("a", encoding="utf-8")
    except OSError as exc:
        raise typer.BadParameter(
            f"cannot write {path}: {exc.strerror}", param_hint="--log"
        ) from None


def check_render_target(target: Path) -> None:
    """Fail before the episode, not after it, when the pictures cannot be written."""
    gif = target.suffix.lower() == ".gif"
    if gif and target.is_dir():
        raise typer.BadParameter(f"{target} is a folder; name a .gif file", param_hint="--render")
    if not gif and target.suffix:
        message = f"{target}: give a .gif file, or a folder (no suffix) for PNG frames"
        raise typer.BadParameter(message, param_hint="--render")
    if target.exists() and not target.is_dir() and not gif:
        message = f"{target} is a file; give a folder for PNG frames"
        raise typer.BadParameter(message, param_hint="--render")
    try:
        (target.parent if gif else target).mkdir(parents=True, exist_ok=True)
        probe = target if gif else target / ".micobot-probe"
        existed = probe.exists()
        probe.touch()
        if not existed:
            probe.unlink()
    except OSError as exc:
        message = f"cannot write {target}: {exc.strerror}"
        raise typer.BadParameter(message, param_hint="--render") from None


def save_frames(frames: list[Any], target: Path) -> None:
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    if target.suffix.lower() == ".gif":
        target.parent.mkdir(parents=True, exist_ok=True)
        images[0].save(target, save_all=True, append_images=images[1:], duration=600, loop=0)
    else:
        target.mkdir(parents=True, exist_ok=True)
        for i, image in enumerate(images):
            image.save(target / f"frame_{i:04d}.png")
