"""Episodes: `micobot run`, `parse`, `chat` and `serve`."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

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
    TaskOption,
    app,
    ask_operator,
    check_choice,
    check_render_target,
    console,
    deprecated_alias,
    engines_from_flags,
    err_console,
    fail,
    load,
    open_log,
    prefer,
    print_event,
    print_usage,
    save_frames,
    writable_folder,
)
from micobot.cli.robot import (
    ListenOption,
    McapOption,
    RobotDeadlineOption,
    RobotOption,
    connect_robot,
    listener,
    open_mcap,
)
from micobot.dialog.acts import Speaker
from micobot.engines import Engine
from micobot.errors import MicobotError
from micobot.interaction import Event, EventKind, Observation, RobotAction, Termination
from micobot.llm.client import fell_back
from micobot.planner import Initiative
from micobot.sim.humans import Mood
from micobot.task import MAX_ALPHA


@app.command()
def run(
    task: TaskOption = "pour_package",
    person_p_help: Annotated[
        float,
        typer.Option(
            help="The simulated person's hidden helpfulness: their chance of agreeing to help "
            "(the robot never reads it; its own estimate is p_H)."
        ),
    ] = 0.7,
    p_help_old: Annotated[float | None, deprecated_alias("--p-help", "--person-p-help")] = None,
    mood: Annotated[Mood, typer.Option(help="How the simulated person speaks.")] = Mood.POSITIVE,
    human_initiative: Annotated[
        float,
        typer.Option(
            help="The legacy person's chance per turn of volunteering, asking or proposing a "
            "split; with any other family, 0 silences the person's initiative."
        ),
    ] = 0.1,
    human_silence: Annotated[float, typer.Option(help="Chance that the human says nothing.")] = 0.0,
    people: Annotated[
        str,
        typer.Option(
            help="The simulated person's family: calibrated, no-negotiation, stubborn, "
            "impatient, legacy, or a profile file (docs/people.md)."
        ),
    ] = "calibrated",
    seed: Annotated[int, typer.Option(min=0, help="The episode's seed.")] = 0,
    alpha: Annotated[
        float | None, typer.Option(help="Human-effort factor; the task's default when omitted.")
    ] = None,
    hierarchy: Annotated[bool, typer.Option(help="Talk about abstract steps.")] = True,
    method: Annotated[
        str,
        typer.Option(
            help="micobot (the dialog stack), ask (the plain first policy), llm (the pure-LLM "
            "baseline), rl (the RL baseline), or any method of `micobot bench` but recb."
        ),
    ] = "micobot",
    initiative: Annotated[
        Initiative,
        typer.Option(
            help="Who may take the initiative (robot: R-init, the human's are not taken up)."
        ),
    ] = Initiative.MIXED,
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
    rl_policy: RlPolicyOption = "default",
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
    log: Annotated[
        Path | None, typer.Option(help="Append the episode's JSONL log to this file.")
    ] = None,
    render: Annotated[
        Path | None, typer.Option(help="Record pictures: a .gif file, or a folder for PNG frames.")
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print one JSON object at the end.")
    ] = False,
    robot: RobotOption = None,
    robot_deadline: RobotDeadlineOption = None,
    mcap: McapOption = None,
) -> None:
    """Run one simulated episode and print the dialog as it happens (offline by default)."""
    from micobot.methods import METHODS, RobotOptions, build
    from micobot.people.zoo import make_person
    from micobot.sim import Collaboration, HumanProfile, layout_task, run_episode

    the_task = load(task)
    p_help = prefer(person_p_help, p_help_old, old="--p-help", new="--person-p-help")
    for hint, value in (
        ("--person-p-help", p_help),
        ("--human-initiative", human_initiative),
        ("--human-silence", human_silence),
    ):
        if not 0.0 <= value <= 1.0:
            raise typer.BadParameter(f"must be in [0, 1], got {value}", param_hint=hint)
    profile = HumanProfile(
        p_help=p_help, mood=mood, initiative=human_initiative, silence=human_silence
    )
    if render is not None:
        check_render_target(render)
    if alpha is not None and not 0 < alpha <= MAX_ALPHA:
        raise typer.BadParameter(f"must be in (0, {MAX_ALPHA:g}]", param_hint="--alpha")
    try:
        layout = layout_task(the_task)
    except MicobotError as exc:
        raise fail(exc) from None
    runnable = [m for m in METHODS if m != "recb"]  # RECB needs MICoBot's measured share
    check_choice(method, runnable, "--method")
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
        flags, need_llm=METHODS[method].needs_llm, allow_fallback=allow_fallback
    )
    if fixed_p_help is not None and not 0.02 <= fixed_p_help <= 1.0:
        raise typer.BadParameter("must be in [0.02, 1]", param_hint="--fixed-p-help")
    recorder = open_mcap(mcap, the_task, method=method, robot=robot) if mcap else None
    remote = connect_robot(robot, the_task, robot_deadline, recorder) if robot else None
    options = RobotOptions(
        alpha=alpha,
        qr=qr,
        rl_policy=rl_policy,
        hierarchy=hierarchy,
        initiative=initiative,
        fixed_p_help=fixed_p_help,
        confirm=ask_operator if confirm_physical else None,
        robot=remote,
    )
    try:
        setup = build(method, the_task, profile, options=options, engines=engines)
    except MicobotError as exc:
        raise fail(exc) from None
    try:
        human = make_person(people, setup.profile, phrasing=engines.human_phrasing())
    except (ValueError, MicobotError) as exc:
        raise typer.BadParameter(str(exc), param_hint="--people") from None
    sim = Collaboration(the_task, layout, human, robot=setup.robot)
    policy = setup.policy
    picture = None
    if render is not None:  # PIL and the drawing only when a picture is asked for
        from micobot.sim.picture import Picture, caption_for

        picture = Picture(the_task, layout)
    frames: list[Any] = []

    def on_turn(observation: Observation, action: RobotAction | None, events: list[Event]) -> None:
        if picture is not None:  # one frame per turn, captioned with who did and said what
            caption = caption_for(observation.turn, events, the_task)
            frames.append(picture.frame(observation.state, caption))
        if not as_json:
            for e in events:
                print_event(e, the_task)

    handle = open_log(log) if log is not None else None
    try:
        result = run_episode(
            sim,
            policy,
            seed,
            log=handle,
            on_turn=on_turn,
            meter=engines.meter,
            recorder=recorder,
        )
    finally:
        for closing in (handle, remote, recorder):
            if closing is not None:
                closing.close()
    if remote is not None and remote.lost is not None:
        err_console.print(f"[bold red]robot lost:[/] {escape(remote.lost)}", soft_wrap=True)
    if render is not None:
        save_frames(frames, render)
    summary = dict(result.summary)
    # an episode with no answer from the model at all is the offline engine's, not this one
    all_fell_back = (
        engines.settings is not None
        and fell_back(summary)
        and not summary.get("llm_calls")
        and not summary.get("llm_cached")
    )
    if as_json:
        summary["dialog"] = result.dialog()
        typer.echo(json.dumps(summary))
    else:
        _print_outcome(summary)
    if all_fell_back and not allow_fallback:
        err_console.print(
            "[bold red]error:[/] the language model answered nothing in this episode: every "
            "LLM part fell back to the offline engine (see the fall-backs above). Fix the "
            "server, or pass --allow-fallback to accept that.",
            soft_wrap=True,
        )
        raise typer.Exit(3)


def _print_outcome(summary: dict[str, Any]) -> None:
    ending = Termination(summary["termination"])
    outcome = "[green]success[/]" if summary["success"] else f"[red]ended, {ending.words}[/]"
    console.print(
        f"\n{outcome}: {summary['steps_completed']}/{summary['steps_total']} steps, "
        f"{summary['human_steps']} by the human ({summary['human_effort_s']:.1f} s of effort), "
        f"{summary['turns']} turns, {summary['time_s']:.0f} s"
    )
    print_usage(summary)


@app.command()
def parse(
    said: Annotated[
        str | None,
        typer.Argument(
            metavar="UTTERANCE", help="What the human says (or give it with --utterance)."
        ),
    ] = None,
    utterance: Annotated[
        str | None, typer.Option("--utterance", "-u", help="What the human says.")
    ] = None,
    task: TaskOption = "pour_package",
    pending_step: Annotated[
        list[int] | None,
        typer.Option(help="A step (1-based) of the robot's pending request; repeatable."),
    ] = None,
    next_step: Annotated[int, typer.Option(help="The first step (1-based) not yet done.")] = 1,
    engine: EngineOption = Engine.OFFLINE,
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
    from micobot.engines import Engine
    from micobot.llm.understanding import LLMParser
    from micobot.planner import Understanding

    if said is not None and utterance is not None:
        raise typer.BadParameter(
            "give the utterance once, as an argument or here", param_hint="--utterance"
        )
    utterance = said if said is not None else utterance
    if utterance is None:
        raise typer.BadParameter("missing: give a value", param_hint="--utterance")
    the_task = load(task)
    n = len(the_task.steps)
    for value, hint in [
        *((p, "--pending-step") for p in pending_step or ()),
        (next_step, "--next-step"),
    ]:
        if not 1 <= value <= n:
            raise typer.BadParameter(f"the task has steps 1 to {n}", param_hint=hint)
    flags = EngineFlags(
        engine,
        nlu=nlu,
        config=llm_config,
        base_url=llm_base_url,
        model=llm_model,
        timeout_s=llm_timeout,
        cache_dir=llm_cache,
    )
    engines = engines_from_flags(flags)
    parser: Understanding = (
        LLMParser(the_task, engines.client)
        if engines.choice.nlu is Engine.LLM
        else OfflineParser(the_task)
    )
    result = parser.parse(
        utterance, pending=tuple(p - 1 for p in pending_step or ()), next_step=next_step - 1
    )
    usage = engines.usage.summary() if engines.usage is not None else {}
    if as_json:
        typer.echo(json.dumps({**result.to_json(), **usage}))
        return
    data = result.to_json()
    console.print(
        f"[bold]{data['act']}[/]  robot steps {data['robot_steps'] or '-'}  "
        f"human steps {data['human_steps'] or '-'}  sentiment {data['sentiment']:+.2f}  "
        f"confidence {data['confidence']:.2f}"
    )
    if usage:
        print_usage(usage)


@app.command()
def chat(
    task: TaskOption = "pour_package",
    seed: Annotated[int, typer.Option(min=0, help="The episode's seed (the robot's luck).")] = 0,
    method: Annotated[
        str,
        typer.Option(help="micobot, ask, or an ablation that can play with a person (r-init ...)."),
    ] = "micobot",
    qr: QrOption = "default",
    confirm_physical: Annotated[
        bool, typer.Option(help="Show each physical action and wait for confirm or block.")
    ] = False,
    engine: EngineOption = Engine.OFFLINE,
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
    robot: RobotOption = None,
    robot_deadline: RobotDeadlineOption = None,
    listen_s: ListenOption = None,
    mcap: McapOption = None,
) -> None:
    """Be the human: type to the robot (Enter alone is silence; /help, /state, /quit, Ctrl-C)."""
    from micobot.methods import METHODS, RobotOptions, build
    from micobot.person import QuitChat, TerminalHuman, plan_tree, step_words
    from micobot.sim import Collaboration, HumanProfile, layout_task, run_episode

    the_task = load(task)
    check_choice(method, [name for name, m in METHODS.items() if m.with_people], "--method")
    flags = EngineFlags(
        engine,
        meta_planner,
        nlu,
        nlg,
        p_help_estimator,
        Engine.OFFLINE,
        llm_config,
        llm_base_url,
        llm_model,
        llm_timeout,
        llm_cache,
    )
    engines = engines_from_flags(flags, allow_fallback=False)  # a person is about to type
    recorder = open_mcap(mcap, the_task, method=method, robot=robot) if mcap else None
    remote = connect_robot(robot, the_task, robot_deadline, recorder) if robot else None
    options = RobotOptions(qr=qr, confirm=ask_operator if confirm_physical else None, robot=remote)
    try:
        layout = layout_task(the_task)
        setup = build(method, the_task, HumanProfile(), options=options, engines=engines)
    except MicobotError as exc:
        raise fail(exc) from None
    policy = setup.policy
    holder: dict[str, Collaboration] = {}

    def state_text() -> str:
        sim = holder["sim"]
        return plan_tree(the_task, tuple(sim.done_by), sim.next_step, policy.report())

    typed = sys.stdin.isatty()

    def read(prompt: str) -> str:
        try:
            line = input(prompt)
        except EOFError:
            return "/quit"
        if not typed:  # lines from a pipe or a file are shown, so the transcript reads whole
            typer.echo(line)
        return line

    # with a robot, the person may speak to it instead of typing
    reader = listener(remote, typer.echo, listen_s) if remote is not None else read
    person = TerminalHuman(reader, lambda line: typer.echo(line), state_text)
    sim = Collaboration(the_task, layout, person, robot=setup.robot)
    holder["sim"] = sim

    def on_turn(observation: Observation, action: RobotAction | None, events: list[Event]) -> None:
        for e in events:
            if e.speaker is Speaker.HUMAN and e.kind is EventKind.DO and e.step is not None:
                typer.echo(f"you did step {e.step + 1}: {step_words(the_task, e.step)}")

    handle = open_log(log)
    try:
        result = run_episode(
            sim,
            policy,
            seed,
            log=handle,
            on_turn=on_turn,
            meter=engines.meter,
            recorder=recorder,
        )
    except (QuitChat, KeyboardInterrupt) as stop:
        # Ctrl-C ends the chat as /quit does: the transcript so far is kept, no traceback.
        how = "quit" if isinstance(stop, QuitChat) else "interrupted"
        handle.write(json.dumps({"ended": how, "turn": sim.turn}) + "\n")
        handle.flush()
        why = "at your request" if how == "quit" else "by Ctrl-C"
        typer.echo(f"\nended {why} at turn {sim.turn}; the transcript so far is in {log}")
        raise typer.Exit(0 if how == "quit" else 130) from None
    finally:
        for closing in (handle, remote, recorder):
            if closing is not None:
                closing.close()
    if remote is not None and remote.lost is not None:
        err_console.print(f"[bold red]robot lost:[/] {escape(remote.lost)}", soft_wrap=True)
    s = result.summary
    ending = Termination(s["termination"])
    outcome = "success" if s["success"] else "ended"
    typer.echo(
        f"{outcome}, {ending.words}: {s['steps_completed']}/{s['steps_total']} steps, "
        f"{s['human_steps']} by you, {s['turns']} turns; transcript in {log}"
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
    mcap_dir: Annotated[
        Path | None,
        typer.Option(help="Record each session as MCAP here too (docs/robot.md)."),
    ] = None,
    robot: RobotOption = None,
    robot_deadline: RobotDeadlineOption = None,
    qr: QrOption = "default",
    engine: EngineOption = Engine.OFFLINE,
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
        err_console.print(
            f"[bold red]error:[/] the browser demo needs the web extra ({escape(str(exc))}): "
            + escape("pip install -e '.[web]'"),
            soft_wrap=True,
        )
        raise typer.Exit(1) from None
    writable_folder(log_dir, "--log-dir")
    if host not in ("127.0.0.1", "localhost", "::1"):
        err_console.print(
            f"[yellow]warning:[/] listening on {escape(host)}: anyone who can reach it can "
            "start sessions (there are no accounts); see docs/web.md",
            soft_wrap=True,
        )
    if robot is not None and max_sessions > 1:  # one robot, one visitor at a time
        err_console.print(
            "[yellow]note:[/] with --robot, one session at a time (--max-sessions 1)",
            soft_wrap=True,
        )
        max_sessions = 1
    flags = EngineFlags(
        engine,
        Engine.OFFLINE,
        nlu,
        nlg,
        p_help_estimator,
        Engine.OFFLINE,
        llm_config,
        llm_base_url,
        llm_model,
        llm_timeout,
        llm_cache,
    )
    engines = engines_from_flags(flags)
    settings = SessionSettings(
        confirm_physical=confirm_physical,
        ttl_s=session_ttl,
        max_sessions=max_sessions,
        log_dir=log_dir,
        qr=qr,
        engines=engines.choice,
        llm=engines.settings,
        mcap_dir=mcap_dir,
        robot_url=robot,
        robot_deadline_s=robot_deadline,
    )
    console.print(f"micobot serve: http://{escape(host)}:{port}/ (Ctrl-C stops it)", soft_wrap=True)
    uvicorn.run(create_app(settings), host=host, port=port, log_level="warning")
