"""Training the robot's models: `collect-rollouts`, `train-qr`, `train-rl`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from micobot.cli.common import (
    TaskOption,
    app,
    console,
    fail,
    load,
    warn,
)
from micobot.errors import MicobotError


@app.command("collect-rollouts")
def collect_rollouts(
    task: TaskOption = "pour_package",
    rollouts: Annotated[int, typer.Option(min=1, help="Attempts per primitive.")] = 100,
    seed: Annotated[int, typer.Option(min=0, help="The rollouts' seed.")] = 0,
    out: Annotated[Path, typer.Option(help="Folder for rollouts.npz and rollouts.json.")] = Path(
        "qr"
    ),
) -> None:
    """Attempt every robot primitive of a task in the simulator from random starts."""
    from micobot.sim.rollouts import collect, save_rollouts

    the_task = load(task)
    data = collect(the_task, rollouts, seed)
    save_rollouts(data, out)
    console.print(f"{len(data.seconds)} samples ({rollouts} per primitive) in {escape(str(out))}")


@app.command("train-qr")
def train_qr_command(
    task: TaskOption = "pour_package",
    rollouts: Annotated[int, typer.Option(min=2, help="Attempts per primitive.")] = 100,
    seed: Annotated[
        int, typer.Option(min=0, help="Seed of the rollouts, the split and the network.")
    ] = 0,
    out: Annotated[Path, typer.Option(help="Folder for the model (and its rollouts).")] = Path(
        "qr"
    ),
) -> None:
    """Learn the robot's Q-function from rollouts (collected if needed) and save it."""
    from micobot.sim.rollouts import train_qr

    the_task = load(task)
    command = f"micobot train-qr --task {task} --rollouts {rollouts} --seed {seed} --out {out}"
    model, errors = train_qr(the_task, out, rollouts=rollouts, seed=seed, command=command)
    table = Table(title=f"Q_R for {the_task.name}: held-out seconds to success, per action")
    for column in ("step", "primitive", "n", "empirical s", "predicted s", "|error| s"):
        table.add_column(column, justify="left" if column == "primitive" else "right")
    for e in errors:
        table.add_row(
            str(e.step + 1),
            e.primitive,
            str(e.samples),
            f"{e.empirical_s:.1f}",
            f"{e.predicted_s:.1f}",
            f"{e.error_s:.1f}",
        )
    console.print(table)
    mean = sum(e.error_s for e in errors) / len(errors)
    iterations = model.schema["iterations"]
    console.print(
        f"mean |error| {mean:.2f} s after {iterations} iterations; saved in {escape(str(out))}"
    )
    if not model.schema.get("converged", True):
        warn(
            f"the network had not converged after {iterations} iterations (scikit-learn's "
            "ConvergenceWarning); judge it by the held-out errors above, or give more "
            "--rollouts"
        )


@app.command("train-rl")
def train_rl_command(
    task: TaskOption = "pour_package",
    timesteps: Annotated[int, typer.Option(min=1, help="Environment steps of PPO.")] = 30_000,
    seed: Annotated[int, typer.Option(min=0, help="Seed of PyTorch, PPO and the episodes.")] = 0,
    out: Annotated[
        Path | None, typer.Option(help="Folder for rl.npz and rl.json (default: models/TASK).")
    ] = None,
) -> None:
    """Train the RL baseline (PPO, the rl extra) against a person who always helps; save it."""
    from micobot.rl import save_actor, train

    the_task = load(task)
    folder = out if out is not None else Path("models") / the_task.name
    command = f"micobot train-rl --task {task} --timesteps {timesteps} --seed {seed} --out {folder}"
    try:
        actor, _ = train(the_task, timesteps=timesteps, seed=seed, command=command)
    except MicobotError as exc:
        raise fail(exc) from None
    save_actor(actor, folder)
    schema = actor.schema
    table = Table(title=f"PPO on {the_task.name}: the last 100 training episodes")
    for column in ("timesteps", "mean return (= success)", "mean length"):
        table.add_column(column, justify="right")
    for point in schema["return_curve"]:
        table.add_row(str(point["timesteps"]), str(point["mean_return"]), str(point["mean_length"]))
    console.print(table)
    for setting, e in schema["evaluation"].items():
        console.print(
            f"deterministic, {setting}: success {e['success']:.0%}, "
            f"{e['steps_completed']:.1f}/{len(the_task.steps)} steps, "
            f"human share {e['human_share']:.2f} ({e['episodes']} episodes)"
        )
    console.print(f"trained in {schema['train_wall_s']} s; saved in {escape(str(folder))}")
