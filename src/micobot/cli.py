"""The ``micobot`` command line: the only place where flags are parsed."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table
from rich.tree import Tree

from micobot.agent import Agent
from micobot.allocation import Allocator, Plan, Solver
from micobot.constraints import ConstraintSet, parse_constraint
from micobot.errors import MicobotError
from micobot.qfunctions import HumanQ
from micobot.task import Task
from micobot.taskfile import builtin_tasks, load_task
from micobot.world import World

app = typer.Typer(
    name="micobot",
    help="A robot and a person share a household task by talking it over (MICoBot).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
tasks_app = typer.Typer(help="List, show and check tasks.", invoke_without_command=True)
app.add_typer(tasks_app, name="tasks")

_out = Console(highlight=False)
_err = Console(stderr=True, highlight=False)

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


def _engines(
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
            raise _fail(exc) from None
    return Engines(choice, settings)


def _print_usage(summary: dict[str, Any]) -> None:
    if (
        not summary.get("llm_calls")
        and not summary.get("llm_cached")
        and not summary.get("llm_failures")
    ):
        return
    fallbacks = summary.get("llm_fallbacks") or {}
    _out.print(
        f"LLM: {summary['llm_calls']} calls ({summary.get('llm_cached', 0)} cached), "
        f"{summary['llm_tokens']} tokens, {summary.get('llm_seconds', 0):.1f} s; "
        f"{summary.get('llm_failures', 0)} failed requests, "
        f"{summary.get('llm_invalid', 0)} invalid answers; fall-backs: "
        + (", ".join(f"{k} {v}" for k, v in fallbacks.items()) or "none")
    )


def _fail(exc: MicobotError) -> typer.Exit:
    _err.print(f"[bold red]error:[/] {escape(str(exc))}", soft_wrap=True)
    return typer.Exit(2)


def _load(spec: str) -> Task:
    try:
        return load_task(spec)
    except MicobotError as exc:
        raise _fail(exc) from None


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
    _out.print(table)


@tasks_app.command("show")
def tasks_show(
    name: Annotated[str, typer.Argument(help="A built-in task name or the path of a task file.")],
) -> None:
    """Print a task's plan hierarchy, with human costs and robot capabilities."""
    task = _load(name)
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
    _out.print(tree)
    if task.description:
        _out.print(escape(task.description))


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
            _err.print(f"[red]✗[/] {escape(str(path))}: {escape(str(exc))}", soft_wrap=True)
            failed = True
        else:
            _out.print(
                f"[green]✓[/] {escape(str(path))}: {task.name}, {len(task.steps)} steps",
                soft_wrap=True,
            )
    if failed:
        raise typer.Exit(1)


@tasks_app.command("estimate-costs")
def tasks_estimate_costs(
    file: Annotated[Path, typer.Argument(help="The task file to complete (edited in place).")],
    engine: EngineOption = "llm",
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
    engines = _engines(engine, llm=(llm_config, llm_base_url, llm_model, llm_timeout, llm_cache))
    try:
        estimates = estimate_costs(file, engines.client, dry_run=dry_run)
    except MicobotError as exc:
        raise _fail(exc) from None
    if not estimates:
        _out.print(f"{escape(str(file))}: every human cost is set by hand; nothing to estimate")
        return
    for e in estimates:
        was = f" (was {e.previous:g} s)" if e.previous is not None else ""
        _out.print(f"step {e.step}: {escape(e.does)}: {e.seconds:g} s{was}")
    verb = "would write" if dry_run else "wrote"
    _out.print(f"{verb} {len(estimates)} estimate(s) to {escape(str(file))}")


@app.command()
def plan(
    task: TaskOption = "pour_package",
    alpha: Annotated[
        float | None, typer.Option(help="Human-effort factor; the task's default when omitted.")
    ] = None,
    p_help: Annotated[
        float, typer.Option("--p-help", help="Probability the human agrees when asked, in (0, 1].")
    ] = 1.0,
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
    solver: Annotated[str, typer.Option(help="dp (exact, fast) or brute (all 2^T).")] = "dp",
    qr: QrOption = "default",
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Allocate every step to the robot or the human by Eq. 1 and print the plan."""
    from micobot.robotq import robot_q  # scikit-learn loads only when a command needs it

    the_task = _load(task)
    world = World(the_task)
    try:
        if solver not in ("dp", "brute"):
            raise typer.BadParameter("use dp or brute", param_hint="--solver")
        if not 0.0 < p_help <= 1.0:
            raise typer.BadParameter("must be in (0, 1]", param_hint="--p-help")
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
            constraints = constraints.add(parse_constraint(text, said_at))
        allocator = Allocator(world, robot_q(world, qr), HumanQ(world), _solver(solver))
        result = allocator.allocate(
            world.initial_state(),
            alpha=alpha if alpha is not None else the_task.alpha,
            p_help=p_help,
            constraints=constraints,
        )
    except MicobotError as exc:
        raise _fail(exc) from None
    if as_json:
        typer.echo(json.dumps(_plan_json(the_task, result, solver)))
    else:
        _print_plan(the_task, world, result)


def _solver(name: str) -> Solver:
    return "brute" if name == "brute" else "dp"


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
    _out.print(table)
    _out.print(
        f"objective {result.objective:.1f} weighted s; human effort {result.human_effort_s:.1f} s "
        f"on {sum(a is Agent.HUMAN for a in result.allocation)} of {len(result.steps)} steps"
    )
    if result.infeasible_for_robot:
        steps = ", ".join(str(i + 1) for i in result.infeasible_for_robot)
        _out.print(f"the robot cannot do step(s) {steps}: they go to the human")
    for c in result.relaxed:
        _out.print(
            f"[yellow]relaxed[/] {c}: it conflicts with what was said before "
            "or with what the robot can do"
        )


@app.command()
def run(
    task: TaskOption = "pour_package",
    p_help: Annotated[
        float, typer.Option("--p-help", help="The simulated human's chance of agreeing to help.")
    ] = 0.7,
    mood: Annotated[
        str, typer.Option(help="positive or negative (how the human speaks).")
    ] = "positive",
    human_initiative: Annotated[
        float,
        typer.Option(help="Chance per turn that the human volunteers, asks or proposes a split."),
    ] = 0.1,
    human_silence: Annotated[float, typer.Option(help="Chance that the human says nothing.")] = 0.0,
    seed: Annotated[int, typer.Option(min=0, help="The episode's seed.")] = 0,
    alpha: Annotated[
        float | None, typer.Option(help="Human-effort factor; the task's default when omitted.")
    ] = None,
    hierarchy: Annotated[bool, typer.Option(help="Talk about abstract steps.")] = True,
    method: Annotated[
        str,
        typer.Option(
            help="micobot (the dialog stack), ask (the plain first policy), llm (the pure-LLM "
            "baseline) or rl (the RL baseline)."
        ),
    ] = "micobot",
    initiative: Annotated[
        str,
        typer.Option(
            help="mixed, robot (R-init: the human's initiatives are not taken up) or human."
        ),
    ] = "mixed",
    fixed_p_help: Annotated[
        float | None,
        typer.Option(help="Keep the robot's p_H at this value (the w/o p_H ablation)."),
    ] = None,
    confirm_physical: Annotated[
        bool,
        typer.Option(
            help="Show each physical action and wait for the operator to confirm or block it."
        ),
    ] = False,
    qr: QrOption = "default",
    engine: EngineOption = "offline",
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
    log: Annotated[
        Path | None, typer.Option(help="Append the episode's JSONL log to this file.")
    ] = None,
    render: Annotated[
        Path | None, typer.Option(help="Record pictures: a .gif file, or a folder for PNG frames.")
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print one JSON object at the end.")
    ] = False,
) -> None:
    """Run one simulated episode and print the dialog as it happens (offline by default)."""
    from micobot.robotq import robot_q
    from micobot.sim import (
        AskForHelpPolicy,
        Collaboration,
        HumanProfile,
        MicobotPolicy,
        Mood,
        OfflineHuman,
        layout_task,
        run_episode,
    )
    from micobot.sim.render import Renderer

    the_task = _load(task)
    moods = [m.value for m in Mood]
    if mood not in moods:
        raise typer.BadParameter(f"'{mood}': use one of {', '.join(moods)}", param_hint="--mood")
    for hint, value in (
        ("--p-help", p_help),
        ("--human-initiative", human_initiative),
        ("--human-silence", human_silence),
    ):
        if not 0.0 <= value <= 1.0:
            raise typer.BadParameter(f"must be in [0, 1], got {value}", param_hint=hint)
    profile = HumanProfile(
        p_help=p_help, mood=Mood(mood), initiative=human_initiative, silence=human_silence
    )
    if render is not None:
        _check_render_target(render)
    if alpha is not None and alpha <= 0:
        raise typer.BadParameter("must be positive", param_hint="--alpha")
    try:
        layout = layout_task(the_task)
    except MicobotError as exc:
        raise _fail(exc) from None
    if method not in ("micobot", "ask", "llm", "rl"):
        raise typer.BadParameter(f"'{method}': use micobot, ask, llm or rl", param_hint="--method")
    parts = (meta_planner, nlu, nlg, p_help_estimator, human_engine)
    engines = _engines(
        engine,
        parts,
        (llm_config, llm_base_url, llm_model, llm_timeout, llm_cache),
        need_llm=method == "llm",
    )
    robot = _operator_gate(the_task) if confirm_physical else None
    human = OfflineHuman(profile, phrasing=engines.human_phrasing())
    sim = Collaboration(the_task, layout, human, robot=robot)
    try:
        q_robot = robot_q(sim.world, qr)
    except MicobotError as exc:
        raise _fail(exc) from None
    if initiative not in ("mixed", "robot", "human"):
        raise typer.BadParameter(
            f"'{initiative}': use mixed, robot or human", param_hint="--initiative"
        )
    if fixed_p_help is not None and not 0.02 <= fixed_p_help <= 1.0:
        raise typer.BadParameter("must be in [0.02, 1]", param_hint="--fixed-p-help")
    policy: Any
    if method == "rl":
        from micobot.rl import RLPolicy

        try:
            policy = RLPolicy(the_task)
        except MicobotError as exc:
            raise _fail(exc) from None
    elif method == "ask":
        policy = AskForHelpPolicy(the_task, alpha=alpha, hierarchy=hierarchy, q_robot=q_robot)
    elif method == "llm":
        from micobot.baselines import LLMAllocationPolicy

        policy = LLMAllocationPolicy(the_task, engines)
    else:
        policy = MicobotPolicy(
            the_task,
            alpha=alpha,
            hierarchy=hierarchy,
            q_robot=q_robot,
            initiative=initiative,
            fixed_p_help=fixed_p_help,
            **engines.policy_parts(the_task),
        )
    renderer = Renderer(sim.world, layout, 16) if render is not None else None
    frames: list[Any] = []

    def on_turn(observation: Any, action: Any, events: list[Any]) -> None:
        if renderer is not None:
            frames.append(renderer.frame(observation.state))
        if not as_json:
            for e in events:
                _print_event(e)

    handle = _open_log(log) if log is not None else None
    try:
        result = run_episode(sim, policy, seed, log=handle, on_turn=on_turn, meter=engines.meter)
    finally:
        if handle is not None:
            handle.close()
    if render is not None:
        _save_frames(frames, render)
    summary = dict(result.summary)
    if as_json:
        summary["dialog"] = result.dialog()
        typer.echo(json.dumps(summary))
        return
    outcome = "[green]success[/]" if summary["success"] else f"[red]{summary['termination']}[/]"
    _out.print(
        f"\n{outcome}: {summary['steps_completed']}/{summary['steps_total']} steps, "
        f"{summary['human_steps']} by the human ({summary['human_effort_s']:.1f} s of effort), "
        f"{summary['turns']} turns, {summary['time_s']:.0f} s"
    )
    _print_usage(summary)


@app.command()
def parse(
    utterance: Annotated[str, typer.Option("--utterance", "-u", help="What the human says.")],
    task: TaskOption = "pour_package",
    pending_step: Annotated[
        list[int] | None,
        typer.Option(help="A step (1-based) of the robot's pending request; repeatable."),
    ] = None,
    next_step: Annotated[int, typer.Option(help="The first step (1-based) not yet done.")] = 1,
    engine: EngineOption = "offline",
    nlu: NluOption = None,
    llm_config: LlmConfigOption = None,
    llm_base_url: LlmUrlOption = None,
    llm_model: LlmModelOption = None,
    llm_timeout: LlmTimeoutOption = None,
    llm_cache: LlmCacheOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Understand one human utterance: its act and its steps (offline parser by default)."""
    from micobot.dialog.understanding import OfflineParser
    from micobot.llm.understanding import LLMParser

    the_task = _load(task)
    n = len(the_task.steps)
    for value, hint in [
        *((p, "--pending-step") for p in pending_step or ()),
        (next_step, "--next-step"),
    ]:
        if not 1 <= value <= n:
            raise typer.BadParameter(f"the task has steps 1 to {n}", param_hint=hint)
    engines = _engines(
        engine,
        (None, nlu, None, None, None),
        (llm_config, llm_base_url, llm_model, llm_timeout, llm_cache),
    )
    parser: Any = (
        LLMParser(the_task, engines.client)
        if engines.choice.nlu == "llm"
        else OfflineParser(the_task)
    )
    result = parser.parse(
        utterance, pending=[p - 1 for p in pending_step or ()], next_step=next_step - 1
    )
    usage = engines.usage.summary() if engines.usage is not None else {}
    if as_json:
        typer.echo(json.dumps({**result.to_json(), **usage}))
        return
    data = result.to_json()
    _out.print(
        f"[bold]{data['act']}[/]  robot steps {data['robot_steps'] or '-'}  "
        f"human steps {data['human_steps'] or '-'}  sentiment {data['sentiment']:+.2f}"
    )
    if usage:
        _print_usage(usage)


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
            "no-hierarchy (default: all but b1 and llm)."
        ),
    ] = "micobot,ask,random,oracle,recb,b2,rl,r-init,h-init,no-p-help,no-hierarchy",
    trials: Annotated[int, typer.Option(min=1, help="Trials per human setting.")] = 10,
    moods: Annotated[str, typer.Option(help="Comma-separated moods.")] = "positive,negative",
    p_help: Annotated[
        str, typer.Option("--p-help", help="Comma-separated p_help values.")
    ] = "0,0.3,0.7,1",
    alpha: Annotated[
        float | None,
        typer.Option(help="The human-effort factor for every method (default: each task's)."),
    ] = None,
    workers: Annotated[int, typer.Option(min=1, help="Worker processes (or Ray CPUs).")] = 1,
    backend: Annotated[str, typer.Option(help="local, or ray (the ray extra).")] = "local",
    out: Annotated[
        Path, typer.Option(help="Folder for episodes.jsonl, the tables and the plot.")
    ] = Path("bench"),
    engine: EngineOption = "offline",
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
    as_json: Annotated[
        bool, typer.Option("--json", help="Print one JSON object at the end.")
    ] = False,
) -> None:
    """Sweep methods against the same simulated people; resumable; writes the paper's tables."""
    from rich.progress import Progress

    from micobot import bench as sweep
    from micobot.baselines import NEEDS_LLM

    tasks = task or ["pour_package", "assemble_car", "pack_gift_box"]
    for name in tasks:
        loaded = _load(name)
        if "rl" in [m.strip() for m in methods.split(",")]:
            from micobot.rl import shipped_actor

            try:  # before any episode runs, not after the other methods' ones
                shipped_actor(loaded)
            except MicobotError as exc:
                raise _fail(exc) from None
    names = [m.strip() for m in methods.split(",") if m.strip()]
    parts = (meta_planner, nlu, nlg, p_help_estimator, human_engine)
    engines = _engines(
        engine,
        parts,
        (llm_config, llm_base_url, llm_model, llm_timeout, llm_cache),
        need_llm=bool(NEEDS_LLM & set(names)),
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
        )
    except ValueError as exc:
        raise typer.BadParameter(str(exc)) from None
    done = sweep.done_keys(out)
    remaining = sum(j.key not in done for j in jobs)
    with Progress(console=_err, disable=as_json) as progress:
        bar = progress.add_task("episodes", total=remaining)
        if backend not in ("local", "ray"):
            raise typer.BadParameter(f"'{backend}': use local or ray", param_hint="--backend")
        try:
            ran = sweep.run_sweep(
                jobs,
                out,
                workers=workers,
                backend=backend,
                on_done=lambda _: progress.advance(bar),
                settings=engines.settings,
            )
        except MicobotError as exc:
            raise _fail(exc) from None
    wanted = {j.key for j in jobs}
    records = [r for r in sweep.load_records(out) if r.get("key") in wanted]
    summary = sweep.summarise(records)
    tables = "\n".join(sweep.table(t, ms) for t, ms in summary.items())
    (out / "tables.md").write_text(tables, encoding="utf-8")
    (out / "summary.json").write_text(json.dumps(summary, indent=2), encoding="utf-8")
    try:
        sweep.plot_success_vs_effort(summary, out / "success_vs_effort.png")
        sweep.plot_p_help(records, out / "p_help.png")
    except ImportError:
        _err.print("matplotlib is not installed: no plot (pip install -e '.[bench]')")
    if as_json:
        overall = sweep.summarise({**r, "task": "all"} for r in records).get("all", {})
        payload = {
            "episodes_run": ran,
            "episodes": len(records),
            "methods": overall,
            "tasks": summary,
        }
        typer.echo(json.dumps(payload))
        return
    _out.print(f"{ran} episodes run, {len(records)} in {escape(str(out))}; tables in tables.md")
    typer.echo(tables)


@app.command()
def chat(
    task: TaskOption = "pour_package",
    seed: Annotated[int, typer.Option(min=0, help="The episode's seed (the robot's luck).")] = 0,
    method: Annotated[str, typer.Option(help="micobot or ask.")] = "micobot",
    qr: QrOption = "default",
    confirm_physical: Annotated[
        bool, typer.Option(help="Show each physical action and wait for confirm or block.")
    ] = False,
    engine: EngineOption = "offline",
    meta_planner: MetaOption = None,
    nlu: NluOption = None,
    nlg: NlgOption = None,
    p_help_estimator: EstimatorOption = None,
    llm_config: LlmConfigOption = None,
    llm_base_url: LlmUrlOption = None,
    llm_model: LlmModelOption = None,
    llm_timeout: LlmTimeoutOption = None,
    llm_cache: LlmCacheOption = None,
    log: Annotated[Path, typer.Option(help="Where the transcript (JSONL) is appended.")] = Path(
        "chat.jsonl"
    ),
) -> None:
    """Be the human: type to the robot (Enter alone is silence; /help, /state, /quit)."""
    from micobot.robotq import robot_q
    from micobot.sim import AskForHelpPolicy, Collaboration, MicobotPolicy, layout_task, run_episode
    from micobot.sim.progress import latest_allocation
    from micobot.sim.terminal import QuitChat, TerminalHuman, plan_tree

    the_task = _load(task)
    if method not in ("micobot", "ask"):
        raise typer.BadParameter(f"'{method}': use micobot or ask", param_hint="--method")
    try:
        layout = layout_task(the_task)
        world_q = robot_q(World(the_task), qr)
    except MicobotError as exc:
        raise _fail(exc) from None
    engines = _engines(
        engine,
        (meta_planner, nlu, nlg, p_help_estimator, "offline"),
        (llm_config, llm_base_url, llm_model, llm_timeout, llm_cache),
    )
    policy: Any = (
        MicobotPolicy(the_task, q_robot=world_q, **engines.policy_parts(the_task))
        if method == "micobot"
        else AskForHelpPolicy(the_task, q_robot=world_q)
    )
    holder: dict[str, Any] = {}

    def state_text() -> str:
        sim = holder["sim"]
        notes = policy.annotations()
        allocation, start = latest_allocation(notes, sim.next_step)
        p_help = float(notes.get("p_help", 0.5))
        return plan_tree(the_task, tuple(sim.done_by), sim.next_step, allocation, start, p_help)

    def read(prompt: str) -> str:
        try:
            return input(prompt)
        except EOFError:
            return "/quit"

    robot = _operator_gate(the_task) if confirm_physical else None
    person = TerminalHuman(read, lambda line: typer.echo(line), state_text)
    sim = Collaboration(the_task, layout, person, robot=robot)
    holder["sim"] = sim

    def on_turn(observation: Any, action: Any, events: list[Any]) -> None:
        for e in events:
            if e.speaker.value == "human" and e.kind == "do":
                typer.echo(f"you did step {e.step + 1}: {e.text}")

    handle = _open_log(log)
    try:
        result = run_episode(sim, policy, seed, log=handle, on_turn=on_turn, meter=engines.meter)
    except QuitChat:
        handle.write(json.dumps({"ended": "quit", "turn": sim.turn}) + "\n")
        typer.echo(f"ended at your request; the transcript so far is in {log}")
        raise typer.Exit(0) from None
    finally:
        handle.close()
    s = result.summary
    outcome = "success" if s["success"] else str(s["termination"])
    typer.echo(
        f"{outcome}: {s['steps_completed']}/{s['steps_total']} steps, {s['human_steps']} by you, "
        f"{s['turns']} turns; transcript in {log}"
    )


@app.command()
def serve(
    host: Annotated[
        str,
        typer.Option(help="The address to listen on (any other than 127.0.0.1 exposes the demo)."),
    ] = "127.0.0.1",
    port: Annotated[int, typer.Option(min=1, max=65535, help="The port.")] = 8000,
    confirm_physical: Annotated[
        bool,
        typer.Option(help="Each physical robot action waits on the page for confirm or block."),
    ] = False,
    session_ttl: Annotated[
        float, typer.Option(min=10.0, help="Seconds an unused session lives before it is ended.")
    ] = 900.0,
    max_sessions: Annotated[
        int, typer.Option(min=1, help="Sessions held at once; more get HTTP 503.")
    ] = 8,
    log_dir: Annotated[
        Path, typer.Option(help="Each session's transcript (JSONL) is written here.")
    ] = Path("serve-logs"),
    qr: QrOption = "default",
    engine: EngineOption = "offline",
    nlu: NluOption = None,
    nlg: NlgOption = None,
    p_help_estimator: EstimatorOption = None,
    llm_config: LlmConfigOption = None,
    llm_base_url: LlmUrlOption = None,
    llm_model: LlmModelOption = None,
    llm_timeout: LlmTimeoutOption = None,
    llm_cache: LlmCacheOption = None,
) -> None:
    """The browser demo: type or speak to the robot in a web page (the `web` extra).

    With --engine llm the model understands the visitor, words the robot's lines and
    estimates p_H; the meta-planner stays offline, so typed words never steer sandboxed code.
    """
    try:
        import uvicorn

        from micobot.web import SessionSettings, create_app
    except ImportError as exc:
        _err.print(
            f"[bold red]error:[/] the browser demo needs the web extra ({escape(str(exc))}): "
            + escape("pip install -e '.[web]'"),
            soft_wrap=True,
        )
        raise typer.Exit(1) from None
    try:
        log_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise typer.BadParameter(
            f"cannot write {log_dir}: {exc.strerror}", param_hint="--log-dir"
        ) from None
    if host not in ("127.0.0.1", "localhost", "::1"):
        _err.print(
            f"[yellow]warning:[/] listening on {escape(host)}: anyone who can reach it can "
            "start sessions (there are no accounts); see docs/web.md",
            soft_wrap=True,
        )
    engines = _engines(
        engine,
        ("offline", nlu, nlg, p_help_estimator, "offline"),
        (llm_config, llm_base_url, llm_model, llm_timeout, llm_cache),
    )
    settings = SessionSettings(
        confirm_physical=confirm_physical,
        ttl_s=session_ttl,
        max_sessions=max_sessions,
        log_dir=log_dir,
        qr=qr,
        engines=engines.choice,
        llm=engines.settings,
    )
    _out.print(f"micobot serve: http://{escape(host)}:{port}/ (Ctrl-C stops it)", soft_wrap=True)
    uvicorn.run(create_app(settings), host=host, port=port, log_level="warning")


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

    the_task = _load(task)
    data = collect(the_task, rollouts, seed)
    save_rollouts(data, out)
    _out.print(f"{len(data.seconds)} samples ({rollouts} per primitive) in {escape(str(out))}")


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

    the_task = _load(task)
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
    _out.print(table)
    mean = sum(e.error_s for e in errors) / len(errors)
    iterations = model.schema["iterations"]
    _out.print(
        f"mean |error| {mean:.2f} s after {iterations} iterations; saved in {escape(str(out))}"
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

    the_task = _load(task)
    folder = out if out is not None else Path("models") / the_task.name
    command = f"micobot train-rl --task {task} --timesteps {timesteps} --seed {seed} --out {folder}"
    try:
        actor, _ = train(the_task, timesteps=timesteps, seed=seed, command=command)
    except MicobotError as exc:
        raise _fail(exc) from None
    save_actor(actor, folder)
    schema = actor.schema
    table = Table(title=f"PPO on {the_task.name}: the last 100 training episodes")
    for column in ("timesteps", "mean return (= success)", "mean length"):
        table.add_column(column, justify="right")
    for point in schema["return_curve"]:
        table.add_row(str(point["timesteps"]), str(point["mean_return"]), str(point["mean_length"]))
    _out.print(table)
    for setting, e in schema["evaluation"].items():
        _out.print(
            f"deterministic, {setting}: success {e['success']:.0%}, "
            f"{e['steps_completed']:.1f}/{len(the_task.steps)} steps, "
            f"human share {e['human_share']:.2f} ({e['episodes']} episodes)"
        )
    _out.print(f"trained in {schema['train_wall_s']} s; saved in {escape(str(folder))}")


def _print_event(event: Any) -> None:
    who = "[green]robot[/]" if event.speaker.value == "robot" else "[blue]human[/]"
    if event.kind == "say":
        _out.print(f"{who} [dim]({escape(event.act or '')})[/] {escape(event.text)}")
    elif event.kind == "do":
        _out.print(f"{who} [dim]does[/] step {event.step + 1}: {escape(event.text)}")
    elif event.kind == "blocked":
        _out.print(f"{who} [yellow]blocked by the operator[/]: {escape(event.text)}")
    else:
        _out.print(f"{who} [red]fails[/] {escape(event.text)}")


def _operator_gate(task: Task) -> Any:
    """The simulator's skills behind the operator's confirm-or-block prompt."""
    from micobot.executors import OperatorGate
    from micobot.sim.collaboration import SimulatedSkills

    def ask_operator(step: Any) -> bool:
        question = f"operator: let the robot do step {step.number}, {step.primitive}?"
        return typer.confirm(question, default=True)

    return OperatorGate(SimulatedSkills(task), ask_operator)


def _open_log(path: Path) -> Any:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        return path.open("a", encoding="utf-8")
    except OSError as exc:
        raise typer.BadParameter(
            f"cannot write {path}: {exc.strerror}", param_hint="--log"
        ) from None


def _check_render_target(target: Path) -> None:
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


def _save_frames(frames: list[Any], target: Path) -> None:
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    if target.suffix.lower() == ".gif":
        target.parent.mkdir(parents=True, exist_ok=True)
        images[0].save(target, save_all=True, append_images=images[1:], duration=600, loop=0)
    else:
        target.mkdir(parents=True, exist_ok=True)
        for i, image in enumerate(images):
            image.save(target / f"frame_{i:04d}.png")


def main() -> None:  # pragma: no cover - the console script calls app directly
    app()
