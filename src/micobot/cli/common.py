"""What every command shares: the app, consoles, common options, the engines from flags,
loading tasks, and the episode helpers."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape

from micobot.errors import MicobotError
from micobot.interaction import Event, EventKind
from micobot.task import Step, Task
from micobot.taskfile import load_task

if TYPE_CHECKING:
    from micobot.engines import Engines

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
RlPolicyOption = Annotated[
    str,
    typer.Option(
        "--rl-policy",
        help="The rl method's policy: default (the one shipped with a built-in task) or a "
        "folder from `micobot train-rl`.",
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


@dataclass(frozen=True)
class EngineFlags:
    """The language-engine flags of a command, as given (``None``: not given).

    Attributes:
        engine: ``--engine``, the engine of every part not named.
        meta, nlu, nlg, p_help, human: ``--meta-planner``, ``--nlu``, ``--nlg``,
            ``--p-help-estimator``, ``--human-engine``.
        config, base_url, model, timeout_s, cache_dir: ``--llm-config``,
            ``--llm-base-url``, ``--llm-model``, ``--llm-timeout``, ``--llm-cache``.
    """

    engine: str = "offline"
    meta: str | None = None
    nlu: str | None = None
    nlg: str | None = None
    p_help: str | None = None
    human: str | None = None
    config: Path | None = None
    base_url: str | None = None
    model: str | None = None
    timeout_s: float | None = None
    cache_dir: Path | None = None


AllowFallbackOption = Annotated[
    bool,
    typer.Option(
        help="Go on when the LLM server cannot be reached, with the offline engine in its "
        "place (such episodes are marked as fallen back, and run exits 0).",
        rich_help_panel=_PANEL,
    ),
]


def engines_from_flags(
    flags: EngineFlags, *, need_llm: bool = False, allow_fallback: bool | None = None
) -> Engines:
    """The language engines the flags ask for (settings only when a model is used).

    Args:
        flags: The command's engine flags.
        need_llm: Load the settings even if no part uses the model (``--method llm``).
        allow_fallback: ``None``: do not look for the server now. ``False``: when a part
            uses the model, make sure its server answers first, and stop with a clear
            message (exit 2) when it does not. ``True``: look, but only warn.
    """
    from micobot.engines import EngineChoice, Engines  # the client imports openai: lazily
    from micobot.llm.settings import load_settings

    try:
        choice = EngineChoice.of(
            flags.engine,
            meta=flags.meta,
            nlu=flags.nlu,
            nlg=flags.nlg,
            p_help=flags.p_help,
            human=flags.human,
        )
    except ValueError as exc:
        raise typer.BadParameter(str(exc)) from None
    settings = None
    if choice.uses_llm or need_llm:
        overrides = {
            "base_url": flags.base_url,
            "model": flags.model,
            "timeout_s": flags.timeout_s,
            "cache_dir": flags.cache_dir,
        }
        try:
            settings = load_settings(overrides, config=flags.config)
        except MicobotError as exc:
            raise fail(exc) from None
    engines = Engines(choice, settings)
    if settings is not None and allow_fallback is not None:
        try:
            engines.client.check()
        except MicobotError as exc:
            if not allow_fallback:
                raise fail(exc) from None
            err_console.print(
                f"[yellow]warning:[/] {escape(str(exc))}; going on with the offline engine "
                "in its place (--allow-fallback)",
                soft_wrap=True,
            )
    return engines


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


def print_event(event: Event) -> None:
    who = "[green]robot[/]" if event.speaker.value == "robot" else "[blue]human[/]"
    step = event.step + 1 if event.step is not None else "?"
    if event.kind is EventKind.SAY:
        console.print(f"{who} [dim]({escape(event.act or '')})[/] {escape(event.text)}")
    elif event.kind is EventKind.DO:
        console.print(f"{who} [dim]does[/] step {step}: {escape(event.text)}")
    elif event.kind is EventKind.BLOCKED:
        console.print(f"{who} [yellow]blocked by the operator[/]: {escape(event.text)}")
    else:
        console.print(f"{who} [red]fails[/] {escape(event.text)}")


def ask_operator(step: Step) -> bool:
    """The operator's confirm-or-block prompt for one physical action (``--confirm-physical``)."""
    question = f"operator: let the robot do step {step.number}, {step.primitive}?"
    return typer.confirm(question, default=True)


def open_log(path: Path) -> IO[str]:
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
