"""`micobot tasks`: list, show, validate and complete task files."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table
from rich.tree import Tree

from micobot.cli.common import (
    EngineFlags,
    EngineOption,
    LlmCacheOption,
    LlmConfigOption,
    LlmModelOption,
    LlmTimeoutOption,
    LlmUrlOption,
    console,
    engines_from_flags,
    err_console,
    fail,
    load,
    tasks_app,
)
from micobot.engines import Engine
from micobot.errors import MicobotError
from micobot.taskfile import builtin_tasks, load_task
from micobot.world import World


@tasks_app.callback()
def tasks_list(ctx: typer.Context) -> None:
    """List the built-in tasks."""
    if ctx.invoked_subcommand is not None:
        return
    table = Table(title="Built-in tasks")
    for column in ("name", "title", "abstract steps", "low-level steps", "robot cannot do"):
        table.add_column(column)
    for name in builtin_tasks():
        task = load_task(name)
        cannot = [str(s.number) for s in task.steps if s.robot.success == 0.0]
        table.add_row(
            name,
            escape(task.title),
            str(len(task.plan)),
            str(len(task.steps)),
            ", ".join(cannot) or "-",
        )
    console.print(table)


@tasks_app.command("show")
def tasks_show(
    name: Annotated[str, typer.Argument(help="A built-in task name or the path of a task file.")],
) -> None:
    """Print a task's plan hierarchy, with human costs and robot capabilities."""
    task = load(name, "NAME")
    world = World(task)
    tree = Tree(
        f"[bold]{escape(task.title)}[/] ({task.name}, version {task.version}, alpha {task.alpha:g})"
    )
    for a, abstract in enumerate(task.plan):
        branch = tree.add(f"[bold]{a + 1}. {escape(abstract.name)}[/]")
        for step in task.steps[task.bundles[a].start : task.bundles[a].stop]:
            cap = step.robot
            robot = "[red]robot cannot[/]" if cap.success == 0.0 else f"robot p={cap.success:g}"
            if cap.success > 0.0 and not cap.recoverable:
                robot += ", failure ends the episode"
            words = world.skill(step.primitive).describe(step.primitive.args)
            branch.add(
                f"{step.number}. [cyan]{step.primitive}[/]  {words}  "
                f"[dim](human {step.human_s:g} s; {robot})[/]"
            )
    console.print(tree)
    if task.description:
        console.print(escape(task.description))


@tasks_app.command("validate")
def tasks_validate(
    files: Annotated[list[Path], typer.Argument(help="Task files to check.")],
) -> None:
    """Check task files; print every problem with its line and a fix."""
    failed = False
    for path in files:
        try:
            task = load_task(path)
            from micobot.sim.layout import layout_task  # the grid: can every site be reached?

            layout_task(task)
        except MicobotError as exc:
            err_console.print(f"[red]✗[/] {escape(str(path))}: {escape(str(exc))}", soft_wrap=True)
            failed = True
        else:
            console.print(
                f"[green]✓[/] {escape(str(path))}: {task.name}, {len(task.steps)} steps",
                soft_wrap=True,
            )
    if failed:
        raise typer.Exit(1)


@tasks_app.command("estimate-costs")
def tasks_estimate_costs(
    file: Annotated[Path, typer.Argument(help="The task file to complete (edited in place).")],
    engine: EngineOption = Engine.LLM,
    llm_config: LlmConfigOption = None,
    llm_base_url: LlmUrlOption = None,
    llm_model: LlmModelOption = None,
    llm_timeout: LlmTimeoutOption = None,
    llm_cache: LlmCacheOption = None,
    dry_run: Annotated[
        bool, typer.Option(help="Print the estimates without writing the file.")
    ] = False,
) -> None:
    """Have a language model estimate the human seconds a task file lacks (as the paper did).

    Steps without `human_s` get one, marked `human_s_estimated: true`; steps marked so get a
    new estimate; numbers set by hand are left alone.
    """
    from micobot.llm.costs import estimate_costs

    if engine != "llm":
        raise typer.BadParameter("estimating costs needs a language model: --engine llm")
    if not file.is_file():
        raise typer.BadParameter(f"no task file at {file}", param_hint="FILE")
    flags = EngineFlags(
        engine,
        config=llm_config,
        base_url=llm_base_url,
        model=llm_model,
        timeout_s=llm_timeout,
        cache_dir=llm_cache,
    )
    engines = engines_from_flags(flags)
    try:
        estimates = estimate_costs(file, engines.client, dry_run=dry_run)
    except MicobotError as exc:
        raise fail(exc) from None
    if not estimates:
        console.print(f"{escape(str(file))}: every human cost is set by hand; nothing to estimate")
        return
    for e in estimates:
        was = f" (was {e.previous:g} s)" if e.previous is not None else ""
        console.print(f"step {e.step}: {escape(e.does)}: {e.seconds:g} s{was}")
    verb = "would write" if dry_run else "wrote"
    console.print(f"{verb} {len(estimates)} estimate(s) to {escape(str(file))}")
