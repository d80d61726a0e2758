"""What every command shares: the app and its conventions, consoles, common options, the
engines from flags, loading tasks, and the episode helpers.

The conventions every command gets without asking (a command added by any module, or a
sub-app added with ``app.add_typer``, inherits them):

- ``-h`` as well as ``--help``; ``micobot --version``; shell completion
  (``--install-completion``, ``--show-completion``);
- one error style, ``error: WHERE: WHAT`` and a line naming the help to read, for click's
  own errors (bad choice, bad number, missing value, unknown option or command) and for
  ``typer.BadParameter`` raised by a command (:class:`MicobotGroup`);
- choices listed in ``--help``: annotate the option with the ``Enum`` of the closed set
  (``Mood``, ``Engine``) or a ``Literal``, never ``str``;
- output not hard-wrapped when piped (the consoles soft-wrap: a line is a line in a log);
- :func:`deprecated_alias` for an old flag name kept working with a warning;
- :func:`writable_folder`: a folder is created only when its parent exists, and the
  command says so.
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape
from typer._click.core import ParameterSource  # typer vendors its own click
from typer._click.exceptions import (
    BadOptionUsage,
    ClickException,
    MissingParameter,
    NoSuchOption,
)
from typer._click.globals import get_current_context
from typer.core import TyperGroup

from micobot.engines import Engine
from micobot.errors import MicobotError
from micobot.interaction import Event, EventKind
from micobot.task import Step, Task
from micobot.taskfile import load_task

if TYPE_CHECKING:
    from micobot.engines import Engines


def _hint(exc: ClickException) -> str | None:
    """Where the error is: the flag or argument, unquoted (``--mood``, ``FILE``)."""
    hint = getattr(exc, "param_hint", None)
    if isinstance(hint, str):
        return hint
    if isinstance(hint, Sequence) and hint:
        return " / ".join(hint)
    param = getattr(exc, "param", None)
    opts = [o for o in getattr(param, "opts", ()) if o.startswith("-")]
    if opts:
        longs = [o for o in opts if o.startswith("--")]
        return str((longs or opts)[0])
    name = getattr(param, "name", None)
    return str(name).upper() if name else None


def error_message(exc: ClickException) -> str:
    """The one line of an error: ``error: WHERE: WHAT`` (``error: WHAT`` when nowhere).

    >>> error_message(BadParameter("'happy' is not one of 'positive', 'negative'.",
    ...                            param_hint="--mood"))
    "error: --mood: 'happy' is not one of positive, negative"
    """
    where = _hint(exc)
    what = exc.message
    if isinstance(exc, MissingParameter):
        what = "missing: give a value" if exc.param_type != "argument" else "missing: give one"
    elif isinstance(exc, NoSuchOption):
        where, what = exc.option_name, "no such option"
        if exc.possibilities:
            what += f" (did you mean {', '.join(sorted(exc.possibilities))}?)"
    elif isinstance(exc, BadOptionUsage):
        where, what = exc.option_name, re.sub(r"^Option '[^']*' ", "", exc.message)
    found = re.fullmatch(r"No such command '(.*)'\.(?: Did you mean '(.*)'\?)?", what)
    if found:
        where, what = f"'{found.group(1)}'", "no such command"
        ctx = getattr(exc, "ctx", None)
        if found.group(2):
            what += f" (did you mean {found.group(2)}?)"
        elif ctx is not None and isinstance(ctx.command, TyperGroup):
            what += f"; the commands are {', '.join(ctx.command.list_commands(ctx))}"
    what = re.sub(r"^value error, ", "", what, flags=re.IGNORECASE)  # typer's coercion prefix
    choice = re.fullmatch(r"(.*) is not one of (.*?)\.?", what)
    if choice:  # typer's Enum and Literal choices: the choices as words, not reprs
        words = re.sub(r"'([^']*)'", r"\1", choice.group(2))
        what = f"{choice.group(1)} is not one of {words}"
    what = what.strip().rstrip(".")
    if what[:1].isupper() and not what[1:2].isupper():
        what = what[0].lower() + what[1:]
    return f"error: {where}: {what}" if where else f"error: {what}"


class MicobotGroup(TyperGroup):
    """The root group: every usage error, from click or a command, in the one style."""

    def main(
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        windows_expand_args: bool = True,
        **extra: Any,
    ) -> Any:
        try:
            code = super().main(args, prog_name, complete_var, False, windows_expand_args, **extra)
        except ClickException as exc:
            if type(exc).__name__ != "NoArgsIsHelpError":  # that one has printed the help
                err_console.print(escape(error_message(exc)), soft_wrap=True)
                ctx = getattr(exc, "ctx", None)
                if ctx is not None:
                    err_console.print(f"(see '{escape(ctx.command_path)} -h')", soft_wrap=True)
            if not standalone_mode:
                raise
            sys.exit(exc.exit_code)
        except typer.Abort:
            err_console.print("error: stopped", soft_wrap=True)
            if not standalone_mode:
                raise
            sys.exit(1)
        if standalone_mode:
            sys.exit(code if isinstance(code, int) else 0)
        return code


app = typer.Typer(
    name="micobot",
    cls=MicobotGroup,
    help="A robot and a person share a household task by talking it over (MICoBot).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)
tasks_app = typer.Typer(help="List, show and check tasks.", invoke_without_command=True)
app.add_typer(tasks_app, name="tasks")


def _version(value: bool) -> None:
    if value:
        from importlib.metadata import PackageNotFoundError, version

        try:
            number = version("micobot")
        except PackageNotFoundError:  # run from a source tree that is not installed
            from micobot import __version__ as number
        typer.echo(f"micobot {number}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """A robot and a person share a household task by talking it over (MICoBot)."""


def _width(stream: IO[str]) -> int | None:
    """The consoles' width: the terminal's, or ``COLUMNS``; piped, wide enough never to cut
    a table or a tree (rich would otherwise wrap or crop them at 80 columns)."""
    if stream.isatty() or os.environ.get("COLUMNS"):
        return None
    return 1000


# soft_wrap: piped output is not cut at 80 columns (a robot's line stays one line in a log)
console = Console(highlight=False, soft_wrap=True, width=_width(sys.stdout))
err_console = Console(stderr=True, highlight=False, soft_wrap=True, width=_width(sys.stderr))


def check_choice(value: str, choices: Sequence[str], flag: str) -> str:
    """``value`` if it is one of ``choices`` (a registry's names, known only at run time).

    Raises:
        typer.BadParameter: in the one style, ``'x' is not one of a, b``.
    """
    if value not in choices:
        raise typer.BadParameter(f"'{value}' is not one of {', '.join(choices)}", param_hint=flag)
    return value


def warn(message: str) -> None:
    """A warning on stderr, in the one style (``warning: WHAT``)."""
    err_console.print(f"[yellow]warning:[/] {escape(message)}", soft_wrap=True)


def deprecated_alias(old: str, new: str) -> Any:
    """A hidden option ``old`` kept working for ``new``; read it with :func:`prefer`.

    ``p_help_old: Annotated[float | None, deprecated_alias("--p-help", "--person-p-help")]``
    """
    return typer.Option(old, hidden=True, help=f"Deprecated: use {new}.")


def prefer(new_value: Any, old_value: Any, *, old: str, new: str) -> Any:
    """``new_value``, or ``old_value`` (with a deprecation warning) when the old flag was given.

    Raises:
        typer.BadParameter: when both flags are given.
    """
    if old_value is None:
        return new_value
    ctx = get_current_context(silent=True)
    given_new = False
    if ctx is not None:
        name = new.lstrip("-").replace("-", "_")
        source = ctx.get_parameter_source(name)
        given_new = source is ParameterSource.COMMANDLINE
    if given_new:
        raise typer.BadParameter(f"give {new} only ({old} is its old name)", param_hint=old)
    warn(f"{old} is deprecated here: use {new}")
    return old_value


def writable_folder(folder: Path, flag: str) -> None:
    """Make sure ``folder`` exists: create it (and say so) when its parent does, else fail.

    Raises:
        typer.BadParameter: when the parent is missing or the folder cannot be made.
    """
    if folder.is_dir():
        return
    if folder.exists():
        raise typer.BadParameter(f"{folder} is a file, not a folder", param_hint=flag)
    if not folder.parent.is_dir():
        raise typer.BadParameter(
            f"no folder {folder.parent}: create it first (nothing is created silently)",
            param_hint=flag,
        )
    try:
        folder.mkdir()
    except OSError as exc:
        raise typer.BadParameter(
            f"cannot create {folder}: {exc.strerror}", param_hint=flag
        ) from None
    err_console.print(f"created folder {escape(str(folder))}", soft_wrap=True)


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
    Engine,
    typer.Option(help="The engine of every language part.", rich_help_panel=_PANEL),
]


def _part(flag: str, what: str) -> Any:
    return typer.Option(
        flag, help=f"{what.capitalize()} (default: --engine).", rich_help_panel=_PANEL
    )


MetaOption = Annotated[Engine | None, _part("--meta-planner", "the meta-planner")]
NluOption = Annotated[Engine | None, _part("--nlu", "understanding the person")]
NlgOption = Annotated[Engine | None, _part("--nlg", "the robot's words")]
EstimatorOption = Annotated[Engine | None, _part("--p-help-estimator", "the p_H estimator")]
HumanEngineOption = Annotated[
    Engine | None, _part("--human-engine", "the simulated person's words")
]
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


def load(spec: str, flag: str = "--task") -> Task:
    """The task ``spec`` names (a built-in name or a file); a bad one is ``flag``'s error."""
    try:
        return load_task(spec)
    except MicobotError as exc:
        raise typer.BadParameter(str(exc), param_hint=flag) from None


def print_event(event: Event, task: Task | None = None) -> None:
    """One event as a line; with ``task``, a step is said in words (as ``tasks show``)."""
    who = "[green]robot[/]" if event.speaker.value == "robot" else "[blue]human[/]"
    step = event.step + 1 if event.step is not None else "?"
    what = event.text
    if task is not None and event.step is not None:
        from micobot.person import step_words

        what = step_words(task, event.step)
    if event.kind is EventKind.SAY:
        console.print(f"{who} [dim]({escape(event.act or '')})[/] {escape(event.text)}")
    elif event.kind is EventKind.DO:
        console.print(f"{who} [dim]does[/] step {step}: {escape(what)}")
    elif event.kind is EventKind.BLOCKED:
        console.print(f"{who} [yellow]blocked by the operator[/]: {escape(what)}")
    else:
        console.print(f"{who} [red]fails[/] step {step}: {escape(what)}")


def ask_operator(step: Step) -> bool:
    """The operator's confirm-or-block prompt for one physical action (``--confirm-physical``)."""
    question = f"operator: let the robot do step {step.number}, {step.primitive}?"
    return typer.confirm(question, default=True)


def open_log(path: Path, flag: str = "--log") -> IO[str]:
    """Open ``path`` to append to; its folder must exist (nothing is created silently)."""
    if not path.parent.is_dir():
        message = f"no folder {path.parent}: create it first, or name a file in an existing one"
        raise typer.BadParameter(message, param_hint=flag)
    try:
        return path.open("a", encoding="utf-8")
    except OSError as exc:
        raise typer.BadParameter(f"cannot write {path}: {exc.strerror}", param_hint=flag) from None


def check_render_target(target: Path) -> None:
    """Fail before the episode, not after it, when the pictures cannot be written.

    A ``.gif`` goes into an existing folder; a folder of PNG frames is created (and the
    command says so) when its parent exists.
    """
    gif = target.suffix.lower() == ".gif"
    if gif and target.is_dir():
        raise typer.BadParameter(f"{target} is a folder; name a .gif file", param_hint="--render")
    if not gif and target.suffix:
        message = f"{target}: give a .gif file, or a folder (no suffix) for PNG frames"
        raise typer.BadParameter(message, param_hint="--render")
    if target.exists() and not target.is_dir() and not gif:
        message = f"{target} is a file; give a folder for PNG frames"
        raise typer.BadParameter(message, param_hint="--render")
    if gif and not target.parent.is_dir():
        message = f"no folder {target.parent}: create it first (nothing is created silently)"
        raise typer.BadParameter(message, param_hint="--render")
    if not gif:
        writable_folder(target, "--render")
    try:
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
    if target.suffix.lower() == ".gif":  # 1.5 s a frame: time to read its caption
        images[0].save(target, save_all=True, append_images=images[1:], duration=1500, loop=0)
    else:
        for i, image in enumerate(images):
            image.save(target / f"frame_{i:04d}.png")
