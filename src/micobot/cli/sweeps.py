"""`micobot bench`: sweeps of methods against the same simulated people."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Literal

import typer
from rich.markup import escape

from micobot.cli.common import (
    AllowFallbackOption,
    EngineFlags,
    EngineOption,
    EstimatorOption,
    HumanEngineOption,
    LlmCacheOption,
    LlmConfigOption,
    LlmModelOption,
    LlmTimeoutOption,
    LlmUrlOption,
    MetaOption,
    NlgOption,
    NluOption,
    QrOption,
    RlPolicyOption,
    app,
    console,
    deprecated_alias,
    engines_from_flags,
    err_console,
    fail,
    load,
    prefer,
    warn,
)
from micobot.engines import Engine
from micobot.errors import MicobotError
from micobot.llm.client import fell_back


@app.command()
def bench(
    task: Annotated[
        list[str] | None,
        typer.Option("--task", "-t", help="Tasks (repeatable; default: the paper's three)."),
    ] = None,
    methods: Annotated[
        str,
        typer.Option(
            help="Comma-separated methods: micobot, ask, random, oracle, recb, b1 and llm "
            "(these two need a language model), b2, rl, r-init, h-init, no-p-help, "
            "no-hierarchy, fixed-qr (default: all but b1 and llm)."
        ),
    ] = "micobot,ask,random,oracle,recb,b2,rl,r-init,h-init,no-p-help,no-hierarchy,fixed-qr",
    trials: Annotated[int, typer.Option(min=1, help="Trials per human setting.")] = 10,
    moods: Annotated[str, typer.Option(help="Comma-separated moods.")] = "positive,negative",
    person_p_help: Annotated[
        str,
        typer.Option(help="Comma-separated values of the simulated person's hidden helpfulness."),
    ] = "0,0.3,0.7,1",
    p_help_old: Annotated[str | None, deprecated_alias("--p-help", "--person-p-help")] = None,
    alpha: Annotated[
        float | None,
        typer.Option(help="The human-effort factor for every method (default: each task's)."),
    ] = None,
    bonuses: Annotated[
        str,
        typer.Option(
            help="How the legacy person combines the explanation and split bonuses: add "
            "(the default) or max (the larger only)."
        ),
    ] = "add",
    people: Annotated[
        str,
        typer.Option(
            help="Comma-separated families of simulated people: calibrated, no-negotiation, "
            "stubborn, impatient, legacy (docs/people.md). One table each."
        ),
    ] = "calibrated",
    seeds: Annotated[
        Literal["dev", "test"],
        typer.Option(help="dev: tune on these; test: report on these (docs/bench.md)."),
    ] = "dev",
    workers: Annotated[int, typer.Option(min=1, help="Worker processes (or Ray CPUs).")] = 1,
    backend: Annotated[
        Literal["local", "ray"], typer.Option(help="Local processes, or Ray (the ray extra).")
    ] = "local",
    out: Annotated[
        Path, typer.Option(help="Folder for episodes.jsonl, the tables and the plot.")
    ] = Path("bench"),
    engine: EngineOption = Engine.OFFLINE,
    meta_planner: MetaOption = None,
    nlu: NluOption = None,
    nlg: NlgOption = None,
    p_help_estimator: EstimatorOption = None,
    human_engine: HumanEngineOption = None,
    llm_config: LlmConfigOption = None,
    llm_base_url: LlmUrlOption = None,
    llm_model: LlmModelOption = None,
    llm_timeout: LlmTimeoutOption = None,
    llm_cache: LlmCacheOption = None,
    allow_fallback: AllowFallbackOption = False,
    qr: QrOption = "default",
    rl_policy: RlPolicyOption = "default",
    as_json: Annotated[
        bool, typer.Option("--json", help="Print one JSON object at the end.")
    ] = False,
) -> None:
    """Sweep methods against the same simulated people; resumable; writes the paper's tables."""
    from rich.progress import Progress

    from micobot import bench as sweep
    from micobot.bench.report import PAPER_TASKS
    from micobot.bench.reporter import Reporter, early_reporting
    from micobot.methods import NEEDS_LLM

    p_help = prefer(person_p_help, p_help_old, old="--p-help", new="--person-p-help")
    names = [m.strip() for m in methods.split(",") if m.strip()]
    # The reporting process is forked first, while this process has no other thread: it
    # imports matplotlib and scipy while the tasks load and the sweep is planned, on the
    # core that would otherwise wait for this one (issue 19); an error here ends it at once.
    tests = "micobot" in names and any(m != "micobot" for m in names)
    with early_reporting(tests=tests) as process:
        tasks = task or list(PAPER_TASKS)
        for name in tasks:
            loaded = load(name)
            if qr != "default":
                from micobot.robotq import robot_q
                from micobot.world import World

                try:  # a model that does not fit is said now, not from a worker
                    robot_q(World(loaded), qr)
                except MicobotError as exc:
                    raise fail(exc) from None
            if "rl" in [m.strip() for m in methods.split(",")]:
                from micobot.rl import load_actor, shipped_actor

                try:  # before any episode runs, not after the other methods' ones
                    if rl_policy == "default":
                        shipped_actor(loaded)
                    else:
                        load_actor(Path(rl_policy), loaded)
                except MicobotError as exc:
                    raise fail(exc) from None
        flags = EngineFlags(
            engine,
            meta_planner,
            nlu,
            nlg,
            p_help_estimator,
            human_engine,
            llm_config,
            llm_base_url,
            llm_model,
            llm_timeout,
            llm_cache,
        )
        engines = engines_from_flags(
            flags, need_llm=bool(NEEDS_LLM & set(names)), allow_fallback=allow_fallback
        )
        try:
            jobs = sweep.plan_sweep(
                tasks,
                names,
                [m.strip() for m in moods.split(",") if m.strip()],
                [float(p) for p in p_help.split(",") if p.strip()],
                trials,
                engine=engines.choice.label(),
                alpha=alpha,
                model=engines.settings.model if engines.settings is not None else None,
                bonuses=bonuses,
                people=[f.strip() for f in people.split(",") if f.strip()],
                seeds=seeds,
                qr=qr,
                rl_policy=rl_policy,
            )
        except ValueError as exc:
            raise typer.BadParameter(str(exc)) from None
        except MicobotError as exc:
            raise fail(exc) from None
        with (
            Reporter(jobs, out, process=process) as reporter,
            Progress(console=err_console, disable=as_json) as progress,
        ):
            bar = progress.add_task("episodes", total=None)

            def started(known: list[dict[str, object]]) -> None:
                done = {r["key"] for r in known if not fell_back(r.get("summary", {}))}  # type: ignore[arg-type]
                progress.update(bar, total=sum(j.key not in done for j in jobs))
                reporter.start(known)

            def finished(record: dict[str, object]) -> None:
                progress.advance(bar)
                reporter.add(record)

            try:
                ran = sweep.run_sweep(
                    jobs,
                    out,
                    workers=workers,
                    backend=backend,
                    on_start=started,
                    on_done=finished,
                    settings=engines.settings,
                    manifest={
                        "command": ["micobot", *sys.argv[1:]],
                        "settings": {
                            "tasks": tasks,
                            "methods": names,
                            "trials": trials,
                            "moods": moods,
                            "p_help": p_help,
                            "alpha": alpha,
                            "bonuses": bonuses,
                            "people": people,
                            "seeds": seeds,
                            "workers": workers,
                            "backend": backend,
                            "engine": engines.choice.label(),
                            "qr": qr,
                            "rl_policy": rl_policy,
                        },
                    },
                )
            except MicobotError as exc:
                raise fail(exc) from None
            report = reporter.finish()
    records, families = report.records, report.families
    labels = sweep.family_labels(records)
    tables = sweep.families_report(families, labels)
    (out / "tables.md").write_text(tables, encoding="utf-8")
    (out / "summary.json").write_text(json.dumps(families, indent=2), encoding="utf-8")
    if report.failed is not None:
        raise report.failed
    if not report.plotted:
        warn("matplotlib is not installed, so no plots: pip install 'micobot[bench]'")
    fallen = sum(fell_back(r.get("summary", {})) for r in records)
    if fallen:
        warn(
            f"{fallen} episode(s) fell back to the offline engine in some language part: "
            "they are shown apart as 'method (fell back)', and a rerun over this folder "
            "plays them again"
        )
    if as_json:
        payload: dict[str, object] = {
            "episodes_run": ran,
            "episodes": len(records),
            "episodes_fell_back": fallen,
            "seeds": seeds,
            "people": {
                family: {
                    "person": labels.get(family, []),
                    "methods": sweep.summarise(
                        {**r, "task": "all"} for r in records if r.get("people", "legacy") == family
                    ).get("all", {}),
                    "tasks": summary,
                }
                for family, summary in families.items()
            },
        }
        typer.echo(json.dumps(payload))
        return
    console.print(f"{ran} episodes run, {len(records)} in {escape(str(out))}; tables in tables.md")
    typer.echo(tables)
