"""`micobot people`: the families of simulated people, and their calibration."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from micobot.cli.common import app, console, err_console

people_app = typer.Typer(help="The simulated people: list the families, calibrate one.")
app.add_typer(people_app, name="people")


@people_app.command("list")
def list_people() -> None:
    """The families of simulated people (`--people` of `run` and `bench`)."""
    from micobot.people.profile import load_profile
    from micobot.people.zoo import FAMILIES, LEGACY

    for family in FAMILIES:
        if family == LEGACY:
            console.print(
                "legacy@1  the person v1: reads the robot's acts, speaks the parser's phrasings"
            )
            continue
        profile = load_profile(family)
        console.print(f"{escape(profile.label)}  {escape(profile.description)}")


@people_app.command()
def calibrate(
    trials: Annotated[int, typer.Option(min=1, help="Trials per setting on the grid.")] = 10,
    refine_trials: Annotated[
        int, typer.Option(min=1, help="Trials per setting for the best few, again.")
    ] = 30,
    predict_trials: Annotated[
        int, typer.Option(min=1, help="Trials per setting for the predicted rows.")
    ] = 10,
    workers: Annotated[int, typer.Option(min=1, help="Worker processes.")] = 2,
    out: Annotated[
        Path | None,
        typer.Option(help="Where to write the profile (default: the package's calibrated.yaml)."),
    ] = None,
) -> None:
    """Fit the person v2 to the paper (Table VI's random, rl and h-init rows on Task 1,
    Table IV's acceptance) on dev seeds, write the profile, and predict the other rows."""
    from micobot.people import calibrate as cal
    from micobot.people.profile import load_profile, profile_folder, write_profile

    target = out or profile_folder() / "calibrated.yaml"
    run = cal.bench_runner(workers)
    fit = cal.calibrate(
        run, trials=trials, refine_trials=refine_trials, on_step=lambda m: err_console.print(m)
    )
    previous = load_profile("calibrated")
    changed = previous.parameters != fit.parameters
    command = (
        f"micobot people calibrate --trials {trials} --refine-trials {refine_trials} "
        f"--predict-trials {predict_trials}"
    )
    profile = cal.fitted_profile(
        fit,
        version=previous.version + 1 if changed else previous.version,
        command=command,
        code=_code_version(),
    )
    write_profile(profile, target)
    load_profile.cache_clear()
    console.print(f"wrote {escape(str(target))} ({profile.label}); RMSE {fit.error:.3f}")
    console.print(json.dumps(profile.parameters.model_dump()))
    console.print(f"probe: {json.dumps(fit.probe)} (paper: {json.dumps(cal.TABLE_IV)})")
    console.print("\nFitted (dev seeds):\n")
    typer.echo(cal.rows_table(fit.rows, fitted=True))
    runs = cal.bench_runner(workers, "test")(cal.PREDICTED, target, predict_trials)
    predicted = cal.as_rows(runs)
    console.print("Predicted, not fitted (test seeds):\n")
    typer.echo(cal.rows_table(predicted, fitted=False))


def _code_version() -> str:
    try:
        done = subprocess.run(
            ["git", "describe", "--always", "--dirty"], capture_output=True, text=True, timeout=10
        )
    except OSError:
        return "unknown"
    return done.stdout.strip() or "unknown"
