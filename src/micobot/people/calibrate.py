"""Calibration: fit the person v2's free parameters to the paper, on rows our strategy
cannot move.

Two stages, both on dev seeds:

1. **Table VI's rows for random, RL and H-init** (Task 1, ``pour_package``; success per
   setting, 8 settings each). None of the three negotiates, so none of them depends on
   MICoBot's dialog strategy: they fix how often the person takes the initiative, how
   that scales with helpfulness, and how refusals and repeated requests wear it down. A
   grid over ``acceptance_floor``, ``initiative``, ``waiting``, ``refusal_memory`` and
   ``annoyance``,
   then the best few again with more trials; the least squared error wins.
2. **Table IV's acceptance** (55% at the first request, 86% after negotiation, with real
   people). A fixed probe, not our strategy: a person who accepts 55% of first requests
   is asked for the
   package opening (both its steps) plainly; on a refusal the robot offers to bring the
   scissors if the person cuts; on another, it says why it cannot cut (each step is
   real: the split asks for less, the explanation gives a new reason). The one bonus
   ``b`` (explanation and split alike, as the paper gives no
   way to tell them apart) is the value on a grid whose eventual acceptance is nearest
   86%.

Then MICoBot's and the other ablations' rows are *predicted*: run, not fitted
(``micobot people calibrate`` prints both; docs/results.md puts them beside the paper).
"""

from __future__ import annotations

import itertools
import tempfile
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from micobot.dialog.acts import HumanAct, RobotAct, Speaker, Utterance
from micobot.interaction import HumanView
from micobot.people.person import Person
from micobot.people.profile import PersonParameters, PersonProfile, write_profile
from micobot.sim.humans import HumanProfile, Mood
from micobot.taskfile import load_task
from micobot.world import World

SETTINGS = tuple(f"{mood} {p:g}" for mood in ("positive", "negative") for p in (0.0, 0.3, 0.7, 1.0))
"""Table VI's eight settings, in its order."""
TABLE_VI: Mapping[str, tuple[float, ...]] = {
    "micobot": (0.3, 0.6, 0.9, 1.0, 0.1, 0.4, 0.9, 0.9),
    "llm": (0.2, 0.2, 0.4, 0.7, 0.3, 0.6, 0.6, 0.6),
    "random": (0.2, 0.5, 0.6, 0.7, 0.2, 0.3, 0.6, 0.7),
    "rl": (0.0, 0.1, 0.4, 1.0, 0.0, 0.1, 0.4, 1.0),
    "r-init": (0.0, 0.3, 0.9, 1.0, 0.0, 0.5, 0.9, 1.0),
    "h-init": (0.0, 0.0, 0.0, 0.0, 0.2, 0.0, 0.0, 0.2),
    "no-p-help": (0.3, 0.5, 0.9, 1.0, 0.2, 0.3, 0.9, 0.9),
    "no-hierarchy": (0.2, 0.4, 0.7, 1.0, 0.0, 0.3, 0.4, 0.8),
}
"""The paper's Table VI: success per setting on Task 1 (simulated, 10 trials each)."""
FITTED_ON = ("random", "rl", "h-init")
PREDICTED = ("micobot", "r-init", "no-p-help", "no-hierarchy")
TABLE_IV = {"initial_acceptance": 0.55, "acceptance_after_negotiation": 0.86}
"""The paper's Table IV (real-world study, MICoBot): acceptance of help requests."""

GRID: Mapping[str, tuple[float, ...]] = {
    "acceptance_floor": (0.0, 0.1, 0.2),
    "initiative": (0.0, 0.01, 0.03),
    "waiting": (0.0, 0.05),
    "refusal_memory": (0.15, 0.3, 0.45),
    "annoyance": (0.0, 0.15, 0.3),
}
"""The grid of stage 1. It is the third: the first (initiative 0.02 to 0.2) put the best
initiative at its bottom with H-init still at 32% (paper 5%); the second (initiative 0
to 0.1, waiting 0 to 0.15, initiative floor 0 or 0.5) found initiative 0 and no waiting
(RMSE 0.10), but random at p_help 0 at 0% where the paper has 20%: the paper's people of
p_help 0 helped now and then, which the acceptance floor now fits. The initiative floor
is fixed at 0 (both grids chose it)."""
BONUSES = tuple(round(0.05 * i, 2) for i in range(11))

Runner = Callable[[Sequence[str], Path, int], Mapping[str, Mapping[str, Sequence[float]]]]
"""Runs methods against a profile file for some trials: method -> setting -> successes."""


@dataclass(frozen=True)
class Fit:
    """A calibration's outcome."""

    parameters: PersonParameters
    error: float  # root mean squared error of the fitted rows, in success rate
    rows: Mapping[str, Mapping[str, float]]  # method -> setting -> success, for the fit
    probe: Mapping[str, float]  # the negotiation probe's acceptances with the fitted bonus


def bench_runner(workers: int = 2, seeds: str = "dev") -> Runner:
    """Runs the methods with :mod:`micobot.bench` on ``pour_package`` (dev seeds for the
    fit; test seeds for the predictions)."""
    from micobot.bench.sweep import load_records, plan_sweep, run_sweep

    def run(
        methods: Sequence[str], profile: Path, trials: int
    ) -> Mapping[str, Mapping[str, Sequence[float]]]:
        with tempfile.TemporaryDirectory() as folder:
            jobs = plan_sweep(
                ["pour_package"], list(methods), trials=trials, people=[str(profile)], seeds=seeds
            )
            run_sweep(jobs, Path(folder), workers=workers)
            records = load_records(Path(folder))
        out: dict[str, dict[str, list[float]]] = {}
        for r in records:
            setting = f"{r['mood']} {r['p_help']:g}"
            out.setdefault(r["method"], {}).setdefault(setting, []).append(
                float(r["summary"]["success"])
            )
        return out

    return run


def rows_error(
    results: Mapping[str, Mapping[str, Sequence[float]]], methods: Iterable[str]
) -> tuple[float, dict[str, dict[str, float]]]:
    """The root mean squared error of the methods' success per setting against Table VI,
    and the rows themselves."""
    rows: dict[str, dict[str, float]] = {}
    squares = []
    for m in methods:
        rows[m] = {}
        for setting, paper in zip(SETTINGS, TABLE_VI[m], strict=True):
            ours = float(np.mean(results[m][setting]))
            rows[m][setting] = ours
            squares.append((ours - paper) ** 2)
    return float(np.sqrt(np.mean(squares))), rows


def probe(parameters: PersonParameters, *, people: int = 2000, seed: int = 0) -> dict[str, float]:
    """The negotiation probe (see the module docstring): the share of people who accept
    the first request, and who accept by the end of the negotiation."""
    task = load_task("pour_package")
    state = World(task).initial_state()
    profile = PersonProfile(name="probe", version=1, description="", parameters=parameters)
    lines = (  # each step of the negotiation is real: less asked, then a new reason
        (RobotAct.ASK_FOR_HELP, "Could you please open the package? Thank you so much!"),
        (
            RobotAct.PROPOSE_SPLIT,
            "How about I bring the scissors to the coffee table, and you open the package "
            "with the scissors?",
        ),
        (
            RobotAct.EXPLAIN_INCAPABILITY,
            "I can't open the package with the scissors myself, I'm afraid. Could you help "
            "with that part?",
        ),
    )
    first = eventual = 0
    rng = np.random.default_rng(seed)
    floor = parameters.acceptance_floor  # the person who accepts 55% of first requests
    p_help = max(0.0, (TABLE_IV["initial_acceptance"] - floor) / (1.0 - floor))
    for i in range(people):
        mood = Mood.POSITIVE if i % 2 == 0 else Mood.NEGATIVE
        person = Person(HumanProfile(p_help=p_help, mood=mood), profile)
        person.reset(task, np.random.default_rng(rng.integers(2**32)))
        for turn, (act, text) in enumerate(lines):
            said = Utterance(Speaker.ROBOT, act, text)
            view = HumanView(task, state, 2, (None,) * 5, frozenset(), said, None, None, turn + 1)
            answer = person.respond(view).utterance
            if answer is not None and answer.act is HumanAct.ACCEPT:
                first += turn == 0
                eventual += 1
                break
    return {"initial_acceptance": first / people, "acceptance_after_negotiation": eventual / people}


def calibrate(
    run: Runner,
    *,
    trials: int = 10,
    refine_trials: int = 30,
    refine: int = 5,
    grid: Mapping[str, Sequence[float]] = GRID,
    on_step: Callable[[str], None] | None = None,
) -> Fit:
    """Fit the free parameters (see the module docstring) and return the fit."""
    base = PersonParameters(initiative_floor=0.0)  # both earlier grids chose 0
    names = list(grid)
    scored: list[tuple[float, PersonParameters]] = []
    with tempfile.TemporaryDirectory() as folder:
        for i, values in enumerate(itertools.product(*(grid[n] for n in names))):
            candidate = base.model_copy(update=dict(zip(names, values, strict=True)))
            path = _profile_file(Path(folder), f"grid{i}", candidate)
            error, _ = rows_error(run(FITTED_ON, path, trials), FITTED_ON)
            scored.append((error, candidate))
            if on_step is not None:
                on_step(f"grid {i + 1}: {dict(zip(names, values, strict=True))} error {error:.3f}")
        scored.sort(key=lambda pair: pair[0])
        best: tuple[float, PersonParameters, dict[str, dict[str, float]]] | None = None
        for j, (_, candidate) in enumerate(scored[:refine]):
            path = _profile_file(Path(folder), f"refine{j}", candidate)
            error, rows = rows_error(run(FITTED_ON, path, refine_trials), FITTED_ON)
            if on_step is not None:
                on_step(f"refine {j + 1}: error {error:.3f} at {refine_trials} trials")
            if best is None or error < best[0]:
                best = (error, candidate, rows)
    assert best is not None
    error, fitted, rows = best
    nearest = min(
        BONUSES,
        key=lambda b: abs(
            probe(fitted.model_copy(update={"explain_bonus": b, "split_bonus": b}))[
                "acceptance_after_negotiation"
            ]
            - TABLE_IV["acceptance_after_negotiation"]
        ),
    )
    fitted = fitted.model_copy(update={"explain_bonus": nearest, "split_bonus": nearest})
    return Fit(fitted, error, rows, probe(fitted))


def fitted_profile(fit: Fit, *, version: int, command: str, code: str) -> PersonProfile:
    """The calibrated family's profile, with how it was made."""
    return PersonProfile(
        name="calibrated",
        version=version,
        description="The person v2 fitted to the paper: Table VI's rows for random, rl and "
        "h-init on Task 1 (dev seeds) and Table IV's acceptance through a fixed probe.",
        parameters=fit.parameters,
        fitted={
            "command": command,
            "code": code,
            "rows_rmse": round(fit.error, 4),
            "rows": {m: {k: round(v, 3) for k, v in r.items()} for m, r in fit.rows.items()},
            "probe": {k: round(v, 3) for k, v in fit.probe.items()},
            "targets": {"table_vi": list(FITTED_ON), "table_iv": dict(TABLE_IV)},
        },
    )


def _profile_file(folder: Path, name: str, parameters: PersonParameters) -> Path:
    path = folder / f"{name}.yaml"
    profile = PersonProfile(name=name, version=1, description="a candidate", parameters=parameters)
    write_profile(profile, path)
    return path


def rows_table(rows: Mapping[str, Mapping[str, float]], *, fitted: bool) -> str:
    """Ours beside the paper, per setting, as Markdown (with each row's error)."""
    lines = [
        "| method | | " + " | ".join(SETTINGS) + " | average | RMSE |",
        "|---|---|" + "---:|" * (len(SETTINGS) + 2),
    ]
    for m, ours in rows.items():
        paper = TABLE_VI[m]
        values = [ours[s] for s in SETTINGS]
        rmse = float(np.sqrt(np.mean([(a - b) ** 2 for a, b in zip(values, paper, strict=True)])))
        tag = "fitted" if fitted else "predicted"
        lines.append(
            f"| {m} | {tag} | "
            + " | ".join(f"{v:.0%}" for v in values)
            + f" | {np.mean(values):.1%} | {rmse:.2f} |"
        )
        lines.append(
            f"| {m} | paper | "
            + " | ".join(f"{v:.0%}" for v in paper)
            + f" | {np.mean(paper):.1%} | |"
        )
    return "\n".join(lines) + "\n"


def as_rows(results: Mapping[str, Mapping[str, Sequence[float]]]) -> dict[str, dict[str, float]]:
    """Each method's success per setting, from its episodes' outcomes."""
    return {m: {s: float(np.mean(v)) for s, v in r.items()} for m, r in results.items()}
