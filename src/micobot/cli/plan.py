"""`micobot plan`: one allocation, as a table or JSON."""

from __future__ import annotations

import json
from typing import Annotated, Any, Literal

import typer
from rich.markup import escape
from rich.table import Table

from micobot.agent import Agent
from micobot.allocation import Allocator, Plan
from micobot.cli.common import (
    QrOption,
    TaskOption,
    app,
    console,
    deprecated_alias,
    fail,
    load,
    prefer,
)
from micobot.constraints import ConstraintSet, parse_constraint
from micobot.errors import MicobotError
from micobot.qfunctions import HumanQ
from micobot.task import Task
from micobot.world import World


@app.command()
def plan(
    task: TaskOption = "pour_package",
    alpha: Annotated[
        float | None, typer.Option(help="Human-effort factor; the task's default when omitted.")
    ] = None,
    robot_p_help: Annotated[
        float,
        typer.Option(help="The robot's estimate p_H that the person agrees when asked, in (0, 1]."),
    ] = 1.0,
    p_help_old: Annotated[float | None, deprecated_alias("--p-help", "--robot-p-help")] = None,
    constraint: Annotated[
        list[str] | None,
        typer.Option(
            "--constraint",
            "-c",
            help="A dialog constraint, oldest first: 4=H, 2=R, 3!=R, H<=2, H<=1@3-5, 2-3 together.",
        ),
    ] = None,
    split: Annotated[
        list[int] | None,
        typer.Option(help="Untie the bundle of this abstract step (1-based); repeatable."),
    ] = None,
    hierarchy: Annotated[
        bool, typer.Option(help="Bundle each abstract step's low-level steps to one agent.")
    ] = True,
    solver: Annotated[
        Literal["dp", "brute"], typer.Option(help="dp: exact and fast; brute: all 2^T.")
    ] = "dp",
    qr: QrOption = "default",
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Allocate every step to the robot or the human by Eq. 1 and print the plan."""
    from micobot.robotq import robot_q  # scikit-learn loads only when a command needs it

    the_task = load(task)
    world = World(the_task)
    p_help = prefer(robot_p_help, p_help_old, old="--p-help", new="--robot-p-help")
    try:
        if not 0.0 < p_help <= 1.0:
            raise typer.BadParameter("must be in (0, 1]", param_hint="--robot-p-help")
        if alpha is not None and alpha <= 0:
            raise typer.BadParameter("must be positive", param_hint="--alpha")
        constraints = ConstraintSet.for_task(the_task, hierarchy=hierarchy)
        for number in split or ():
            if not 1 <= number <= len(the_task.plan):
                raise typer.BadParameter(
                    f"the task has abstract steps 1 to {len(the_task.plan)}", param_hint="--split"
                )
            constraints = constraints.untie(the_task.bundles[number - 1])
        for said_at, text in enumerate(constraint or ()):
            try:
                constraints = constraints.add(parse_constraint(text, said_at))
            except MicobotError as exc:
                raise typer.BadParameter(str(exc), param_hint="--constraint") from None
        allocator = Allocator(world, robot_q(world, qr), HumanQ(world), solver)
        result = allocator.allocate(
            world.initial_state(),
            alpha=alpha if alpha is not None else the_task.alpha,
            p_help=p_help,
            constraints=constraints,
        )
    except MicobotError as exc:
        raise fail(exc) from None
    if as_json:
        typer.echo(json.dumps(_plan_json(the_task, result, solver)))
    else:
        _print_plan(the_task, world, result)


def _plan_json(task: Task, result: Plan, solver: str) -> dict[str, Any]:
    return {
        "task": task.name,
        "alpha": result.alpha,
        "p_help": result.p_help,
        "solver": solver,
        "allocation": [a.value for a in result.allocation],
        "objective": result.objective,
        "human_effort_s": result.human_effort_s,
        "steps": [
            {
                "step": s.step.number,
                "abstract": s.step.abstract + 1,
                "primitive": str(s.step.primitive),
                "agent": s.agent.value,
                "q_robot": s.q_robot,
                "q_human": s.q_human,
                "weighted": s.weighted,
            }
            for s in result.steps
        ],
        "relaxed": [str(c) for c in result.relaxed],
        "infeasible_for_robot": [i + 1 for i in result.infeasible_for_robot],
    }


def _print_plan(task: Task, world: World, result: Plan) -> None:
    table = Table(
        title=f"{escape(task.title)}: alpha {result.alpha:g}, p_help {result.p_help:g} "
        f"(human weight {result.alpha / result.p_help:.3g})"
    )
    for column, justify in (
        ("step", "right"),
        ("primitive", "left"),
        ("agent", "center"),
        ("Q_R (s)", "right"),
        ("Q_H (s)", "right"),
        ("weighted", "right"),
    ):
        table.add_column(column, justify=justify)  # type: ignore[arg-type]
    current = -1
    for s in result.steps:
        if s.step.abstract != current:
            current = s.step.abstract
            table.add_row(
                "", f"[bold]{current + 1}. {escape(task.plan[current].name)}[/]", "", "", "", ""
            )
        agent = "[green]R[/]" if s.agent is Agent.ROBOT else "[blue]H[/]"
        q_r = "—" if s.step.index in result.infeasible_for_robot else f"{s.q_robot:.1f}"
        table.add_row(
            str(s.step.number),
            str(s.step.primitive),
            agent,
            q_r,
            f"{s.q_human:.1f}",
            f"{s.weighted:.1f}",
        )
    console.print(table)
    console.print(
        f"objective {result.objective:.1f} weighted s; human effort {result.human_effort_s:.1f} s "
        f"on {sum(a is Agent.HUMAN for a in result.allocation)} of {len(result.steps)} steps"
    )
    if result.infeasible_for_robot:
        steps = ", ".join(str(i + 1) for i in result.infeasible_for_robot)
        console.print(f"the robot cannot do step(s) {steps}: they go to the human")
    for c in result.relaxed:
        console.print(
            f"[yellow]relaxed[/] {c}: it conflicts with what was said before "
            "or with what the robot can do"
        )
