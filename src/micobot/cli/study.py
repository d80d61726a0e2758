"""The user study: `micobot study init | serve | simulate | export | analyze` (docs/study.md)."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from micobot.cli.common import (
    EngineFlags,
    LlmCacheOption,
    LlmConfigOption,
    LlmModelOption,
    LlmTimeoutOption,
    LlmUrlOption,
    QrOption,
    app,
    console,
    engines_from_flags,
    err_console,
    fail,
)
from micobot.errors import MicobotError

if TYPE_CHECKING:
    from micobot.llm.settings import LLMSettings
    from micobot.study.design import LoadedDesign

study_app = typer.Typer(
    help="Run the paper's user study: design, serve, simulate, export, analyze (docs/study.md).",
    no_args_is_help=True,
)
app.add_typer(study_app, name="study")

_STUDY_EXTRA = ("sqlalchemy", "alembic", "pyarrow")  # pyproject.toml's `study` extra


@study_app.callback()
def _needs_the_study_extra() -> None:
    """Every study command stores or reads a database: without the extra, say so."""
    import importlib.util

    missing = [name for name in _STUDY_EXTRA if importlib.util.find_spec(name) is None]
    if missing:
        err_console.print(
            f"[bold red]error:[/] the study needs the study extra ({', '.join(missing)} "
            "missing): " + escape("pip install -e '.[study]'"),
            soft_wrap=True,
        )
        raise typer.Exit(1)


DesignOption = Annotated[Path, typer.Option("--design", help="The study's design file (YAML).")]
DbOption = Annotated[
    str,
    typer.Option(
        "--db", help="A SQLite file's path, or a database URL (postgresql+psycopg://...)."
    ),
]
DbArgument = Annotated[str, typer.Argument(help="The study's database: a SQLite path or a URL.")]


def _design(path: Path) -> LoadedDesign:
    from micobot.study.design import load_design

    try:
        return load_design(path)
    except MicobotError as exc:
        raise fail(exc) from None


def _llm(
    loaded: LoadedDesign,
    config: Path | None,
    base_url: str | None,
    model: str | None,
    timeout: float | None,
    cache: Path | None,
) -> LLMSettings | None:
    if not any(c.needs_llm for c in loaded.design.conditions):
        return None
    flags = EngineFlags(
        "offline", None, None, None, None, None, config, base_url, model, timeout, cache
    )
    return engines_from_flags(flags, need_llm=True).settings


def _store(target: str) -> Any:
    from micobot.study.store import Store

    try:
        return Store(target)
    except MicobotError as exc:
        raise fail(exc) from None


@study_app.command("init")
def init(folder: Annotated[Path, typer.Argument(help="Where to write the designs.")]) -> None:
    """Write two ready designs: paper.yaml (micobot against llm) and offline.yaml."""
    from micobot.study import write_designs

    written = write_designs(str(folder))
    for path in written:
        console.print(f"wrote {escape(path)}", soft_wrap=True)
    if not written:
        console.print(f"{escape(str(folder))} already holds paper.yaml and offline.yaml")


@study_app.command("serve")
def serve(
    design: DesignOption,
    db: DbOption = "study.db",
    host: Annotated[str, typer.Option(help="The address to listen on.")] = "127.0.0.1",
    port: Annotated[int, typer.Option(min=1, max=65535, help="The port.")] = 8100,
    log_dir: Annotated[
        Path, typer.Option(help="Each trial's transcript (JSONL) is also written here.")
    ] = Path("study-logs"),
    enroll: Annotated[
        int, typer.Option(min=0, help="Enrol this many participants now and print their links.")
    ] = 0,
    qr: QrOption = "default",
    llm_config: LlmConfigOption = None,
    llm_base_url: LlmUrlOption = None,
    llm_model: LlmModelOption = None,
    llm_timeout: LlmTimeoutOption = None,
    llm_cache: LlmCacheOption = None,
) -> None:
    """The study server: participants' pages at /p/CODE, the experimenter's at /experimenter.

    The experimenter's secret comes from MICOBOT_STUDY_SECRET (no default).
    """
    try:
        import uvicorn

        from micobot.study.server import SECRET_ENV, check_secret, create_study_app
        from micobot.study.service import Study
        from micobot.web.sessions import SessionSettings
    except ImportError as exc:
        err_console.print(
            f"[bold red]error:[/] the study server needs the web and study extras "
            f"({escape(str(exc))}): " + escape("pip install -e '.[web,study]'"),
            soft_wrap=True,
        )
        raise typer.Exit(1) from None
    loaded = _design(design)
    try:
        secret = check_secret(os.environ.get(SECRET_ENV))
    except MicobotError as exc:
        raise fail(exc) from None
    llm = _llm(loaded, llm_config, llm_base_url, llm_model, llm_timeout, llm_cache)
    settings = SessionSettings(ttl_s=3600.0, log_dir=log_dir, qr=qr, llm=llm, max_sessions=10_000)
    store = _store(db)
    try:
        study = Study(loaded, store, settings)
    except MicobotError as exc:
        raise fail(exc) from None
    base = f"http://{host}:{port}"
    for _ in range(enroll):
        p = study.enroll()
        console.print(f"participant {p.number}: {base}/p/{p.code}", soft_wrap=True)
    console.print(
        f"micobot study serve: {base}/experimenter (database {escape(store.url)}; Ctrl-C stops it)",
        soft_wrap=True,
    )
    uvicorn.run(create_study_app(study, secret), host=host, port=port, log_level="warning")


@study_app.command("simulate")
def simulate(
    design: DesignOption,
    participants: Annotated[int, typer.Option(min=1, help="Simulated participants.")] = 18,
    db: DbOption = "study.db",
    qr: QrOption = "default",
    llm_config: LlmConfigOption = None,
    llm_base_url: LlmUrlOption = None,
    llm_model: LlmModelOption = None,
    llm_timeout: LlmTimeoutOption = None,
    llm_cache: LlmCacheOption = None,
) -> None:
    """Play the whole path with simulated people (and a model's answers) into the database."""
    from micobot.study.service import Study
    from micobot.study.simulate import simulate as run
    from micobot.web.sessions import SessionSettings

    loaded = _design(design)
    llm = _llm(loaded, llm_config, llm_base_url, llm_model, llm_timeout, llm_cache)
    store = _store(db)
    try:
        study = Study(loaded, store, SessionSettings(qr=qr, llm=llm))
        done = run(study, participants, llm=llm)
    except MicobotError as exc:
        raise fail(exc) from None
    finally:
        store.close()
    console.print(
        f"simulated {done.participants} participants ({done.trials} trials) in "
        f"{done.seconds:.1f} s into {escape(store.url)}",
        soft_wrap=True,
    )
    if done.fell_back:
        err_console.print(
            f"[yellow]warning:[/] in {done.fell_back} trials the language model failed and a "
            "part fell back to the offline engine (is the model server up? docs/llm.md): "
            "`study analyze` counts them apart, never under their condition",
            soft_wrap=True,
        )


@study_app.command("export")
def export(
    db: DbArgument,
    out: Annotated[Path, typer.Option("--out", help="The folder for the CSV and Parquet files.")],
) -> None:
    """Write participants, trials, answers, events and inputs as CSV and Parquet."""
    from micobot.study.export import export as write

    store = _store(db)
    try:
        counts = write(store, out)
    except MicobotError as exc:
        raise fail(exc) from None
    finally:
        store.close()
    for name, n in counts.items():
        console.print(f"{escape(str(out / name))}.csv/.parquet: {n} rows", soft_wrap=True)


@study_app.command("analyze")
def analyze(
    db: DbArgument,
    json_out: Annotated[bool, typer.Option("--json", help="Print the tables as JSON.")] = False,
    plots: Annotated[
        Path | None, typer.Option(help="Write the Likert bars (Fig. 6) into this folder.")
    ] = None,
) -> None:
    """The paper's Table I and Table III from the data, with each test's statistic and p."""
    from micobot.study.analysis import analyze as run
    from micobot.study.analysis import plot_likert, to_json

    started = time.perf_counter()
    store = _store(db)
    try:
        report = run(store)
    except MicobotError as exc:
        raise fail(exc) from None
    finally:
        store.close()
    if plots is not None:
        plot_likert(report, plots / "likert.png")
    if json_out:
        typer.echo(to_json(report))
        return
    _print(report)
    if plots is not None:
        console.print(f"wrote {escape(str(plots / 'likert.png'))}")
    console.print(f"[dim]{time.perf_counter() - started:.2f} s[/]")


def _fmt(cell: dict[str, Any] | float | None, pct: bool = False) -> str:
    if cell is None:
        return "-"
    if isinstance(cell, dict):
        if cell["mean"] is None:
            return "-"
        sd = "" if cell["sd"] is None else f" ± {cell['sd']:.1f}"
        return f"{cell['mean']:.1f}{sd}"
    return f"{cell:.1f}"


def _print(report: dict[str, Any]) -> None:
    p = report["participants"]
    console.print(
        f"design {report['design']['name']} v{report['design']['version']}: "
        f"{p['enrolled']} enrolled, {p['complete']} complete, {p['incomplete']} incomplete, "
        f"{p['declined']} declined ({p['simulated']} simulated); "
        f"{report['trials_counted']} trials counted, {report['trials_failed']} failed"
    )
    for name, c in report["conditions"].items():
        if c["trials_fell_back"]:
            console.print(
                f"[yellow]{name}: {c['trials_fell_back']} trials fell back to the offline "
                "engine (the model failed): not counted[/]"
            )
    names = list(report["conditions"])
    table = Table(title="Table I: per condition")
    table.add_column("metric")
    for n in names:
        table.add_column(n, justify="right")
    rows: list[tuple[str, str]] = [
        ("entire-task success (%)", "success_pct"),
        ("steps completed (%)", "steps_completed_pct"),
        ("steps done by the person (%)", "human_share_pct"),
        ("preferring it (%)", "preferred_pct"),
    ]
    for label, key in rows:
        table.add_row(label, *(_fmt(report["conditions"][n][key]) for n in names))
    for q in report["questionnaire"]:
        table.add_row(
            f"{q['id']} (/5)", *(_fmt(report["conditions"][n]["likert"][q["id"]]) for n in names)
        )
    console.print(table)
    tests = Table(title="Table III: tests against " + report["reference"])
    for column in ("metric", "other", "test", "n", "statistic", "p"):
        tests.add_column(column)
    for t in report["tests"]:
        stat = "-" if t["statistic"] is None else f"{t['statistic']:.3g}"
        pv = "-" if t["p_value"] is None else f"{t['p_value']:.4g}"
        test = t["test"].split(" (")[0]
        tests.add_row(t["metric"], t["other"], test, str(t["n"]), stat, pv)
    console.print(tests)
