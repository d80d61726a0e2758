"""Trusted programs: the offline meta-planner's own run in process, with the sandbox's calls."""

from __future__ import annotations

import _thread
import ast
import multiprocessing
import threading
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from micobot.agent import Agent
from micobot.dialog.acts import HumanAct
from micobot.dialog.understanding import Parse
from micobot.errors import MicobotError, ProgramError, ProgramFault
from micobot.people import make_person
from micobot.planner import Initiative
from micobot.program import sandbox as sandbox_module
from micobot.program.api import ALLOCATION_API, SELECTION_API, selection_inputs
from micobot.program.metaplanner import Context, OfflineMetaPlanner, offline_strategy
from micobot.program.sandbox import Call, Sandbox
from micobot.program.trust import (
    SANDBOX_ALL_VARIABLE,
    TrustedRunner,
    is_trusted,
    program_runner,
    sandbox_all_requested,
)
from micobot.program.worker import Limits, execute
from micobot.robot import MicobotPolicy
from micobot.sim import Collaboration, HumanProfile, Mood, layout_task, run_episode
from micobot.taskfile import builtin_tasks, load_task

TASKS = {name: load_task(name) for name in builtin_tasks()}
SLOW = settings(
    max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


@pytest.fixture(scope="module")
def sandbox() -> Iterator[Sandbox]:
    """A sandbox every program goes to (the reference)."""
    with Sandbox() as box:
        yield box


def outcome(run, source, inputs, api) -> tuple[str, object]:
    try:
        return ("ok", run(source, inputs, api))
    except ProgramError as exc:
        return (type(exc).__name__, str(exc))


@st.composite
def offline_turns(draw, *, silence: bool = True):
    """A task, a parse of what the person said, and what the planner holds at that turn."""
    task = TASKS[draw(st.sampled_from(sorted(TASKS)))]
    n = len(task.steps)
    steps = st.lists(st.integers(0, n - 1), max_size=min(n, 6), unique=True).map(tuple)
    parses = st.builds(Parse, st.sampled_from(list(HumanAct)), steps, steps, st.floats(-1, 1))
    heard = draw(st.none() | parses if silence else parses)
    proposal = draw(st.none() | st.tuples(steps, steps))
    next_step = draw(st.integers(0, n))
    context = Context(task, heard, draw(steps), proposal, next_step=next_step)
    return task, context


@st.composite
def selection_turns(draw):
    """Inputs of the selection program, as the planner builds them, at random."""
    task, context = draw(offline_turns())
    n = len(task.steps)
    next_step = min(context.next_step, n - 1)
    steps = st.lists(st.integers(0, n - 1), max_size=min(n, 6), unique=True)
    heard = context.heard
    heard_data = None
    if heard is not None:
        heard_data = {
            "act": heard.act.value,
            "robot_steps": [s + 1 for s in heard.robot_steps],
            "human_steps": [s + 1 for s in heard.human_steps],
        }
    remaining = n - next_step
    allocation = draw(
        st.lists(st.sampled_from(list(Agent)), min_size=remaining, max_size=remaining)
    )
    return selection_inputs(
        task=task,
        next_step=next_step,
        allocation=allocation,
        infeasible=draw(steps),
        heard=heard_data,
        pending=draw(steps),
        refused=draw(steps),
        explained=draw(steps),
        relaxed=draw(st.lists(st.text(max_size=12), max_size=2)),
        p_help=draw(st.floats(0.02, 0.98)),
        initiative=draw(st.sampled_from(list(Initiative))).value,
        hierarchy=draw(st.booleans()),
        split_offered=draw(st.booleans()),
        last_request=draw(steps),
        repeats=draw(st.integers(0, 4)),
        promised=draw(steps),
    )


@SLOW
@given(offline_turns(silence=False))
def test_an_offline_allocation_program_gives_in_process_the_calls_the_worker_gives(sandbox, turn):
    _, context = turn
    program = OfflineMetaPlanner().write(context)
    inputs = {"heard": None, "next_step": context.next_step + 1}
    runner = TrustedRunner(Sandbox())  # a sandbox of its own: its worker must never start
    assume(program.allocation.strip())  # the planner sends no empty program anywhere
    here = outcome(runner.run, program.allocation, inputs, ALLOCATION_API)
    there = outcome(sandbox.run, program.allocation, inputs, ALLOCATION_API)
    assert (runner.in_process, runner.sandboxed, runner.worker_pid) == (1, 0, None)
    assert here == there
    assert here[0] == "ok"  # the offline meta-planner's programs run
    runner.close()


@SLOW
@given(selection_turns())
def test_the_shipped_strategy_gives_in_process_the_decision_the_worker_gives(sandbox, inputs):
    runner = TrustedRunner(Sandbox())
    here = outcome(runner.run, offline_strategy(), inputs, SELECTION_API)
    there = outcome(sandbox.run, offline_strategy(), inputs, SELECTION_API)
    assert (runner.in_process, runner.sandboxed, runner.worker_pid) == (1, 0, None)
    assert here == there
    assert here[0] == "ok"
    assert here[1]  # it always decides something
    runner.close()


def test_faults_and_copies_are_the_same_in_process_as_in_the_worker(sandbox):
    # The strategy reads inputs the planner always gives; without them it faults the same way.
    here = TrustedRunner(Sandbox())
    assert outcome(here.run, offline_strategy(), {}, SELECTION_API) == outcome(
        sandbox.run, offline_strategy(), {}, SELECTION_API
    )
    assert outcome(here.run, offline_strategy(), {}, SELECTION_API)[0] == "ProgramRejected"
    # Integers far outside the plan come back as they are; the host's check refuses them.
    source = 'assign(987654321, "R")\nuntie(123456789)\n'
    inputs = {"heard": None, "next_step": 1}
    calls = here.run(source, inputs, ALLOCATION_API)
    assert calls == [Call("assign", (987654321, "R")), Call("untie", (123456789,))]
    assert calls == sandbox.run(source, inputs, ALLOCATION_API)
    # The inputs are checked and copied as plain data in process too.
    odd: Any
    for odd in (np.int64(1), {1, 2}, [[[[[[1]]]]]]):
        with pytest.raises(TypeError, match="input 'next_step'"):
            here.run(source, {"heard": None, "next_step": odd}, ALLOCATION_API)
        with pytest.raises(TypeError, match="input 'next_step'"):
            sandbox.run(source, {"heard": None, "next_step": odd}, ALLOCATION_API)
    with pytest.raises(ValueError, match="larger than"):
        here.run(source, {"heard": "x" * 2_000_000, "next_step": 1}, ALLOCATION_API)
    assert here.worker_pid is None
    here.close()


def test_a_program_run_in_process_is_checked_once_and_its_code_kept(monkeypatch):
    # The sandbox's own check and the worker's function used to check a new program twice
    # (0.25 ms each for an allocation of a dozen lines): the tree checked is compiled once.
    from micobot.program import worker as worker_module

    checks: list[str] = []
    real = sandbox_module.check_program

    def counted(source: str, *args: Any, **kwargs: Any) -> ast.Module:
        checks.append(source)
        return real(source, *args, **kwargs)

    monkeypatch.setattr(sandbox_module, "check_program", counted)
    monkeypatch.setattr(worker_module, "check_program", counted)
    box = Sandbox()
    source = 'assign(2, "H")\nforbid(3, "R")\nuntie(4)\n'
    inputs = {"heard": None, "next_step": 1}
    first = box.run_in_process(source, inputs, ALLOCATION_API)
    assert first == [Call("assign", (2, "H")), Call("forbid", (3, "R")), Call("untie", (4,))]
    assert checks == [source]
    assert box.run_in_process(source, inputs, ALLOCATION_API) == first
    assert checks == [source]  # the second run neither checks nor compiles again
    with pytest.raises(ProgramError):  # a program that fails the check still raises
        box.run_in_process("import os\n", inputs, ALLOCATION_API)
    assert box.worker_pid is None
    box.close()


def canonical(source: str) -> str | None:
    """The program rewritten from its syntax tree in the offline form, or ``None`` when a
    statement is anything but such a call (independent of the pattern under test)."""
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return None
    lines = []
    for stmt in tree.body:
        if not (isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Call)):
            return None
        call = stmt.value
        if not isinstance(call.func, ast.Name) or call.keywords:
            return None
        args = call.args
        if not args or not isinstance(args[0], ast.Constant) or type(args[0].value) is not int:
            return None
        n = args[0].value
        if n < 1:
            return None
        if call.func.id == "untie" and len(args) == 1:
            lines.append(f"untie({n})\n")
        elif call.func.id in ("assign", "forbid") and len(args) == 2:
            agent = args[1]
            if not (isinstance(agent, ast.Constant) and agent.value in ("R", "H")):
                return None
            lines.append(f'{call.func.id}({n}, "{agent.value}")\n')
        else:
            return None
    return "".join(lines)


def mutated(text: str, data) -> str:
    """``text`` with one to three characters inserted, deleted or replaced."""
    alphabet = st.sampled_from(list("assignforbiduntie()\", RH0123456789\n#;+-_.x\t\\'٣"))
    for _ in range(data.draw(st.integers(1, 3))):
        at = data.draw(st.integers(0, len(text)))
        how = data.draw(st.sampled_from(["insert", "delete", "replace"]))
        char = data.draw(alphabet)
        if how == "insert":
            text = text[:at] + char + text[at:]
        elif how == "delete":
            text = text[:at] + text[at + 1 :]
        else:
            text = text[:at] + char + text[at + 1 :]
    return text


@settings(max_examples=400, deadline=None)
@given(offline_turns(silence=False), st.data())
def test_an_altered_allocation_line_is_trusted_only_if_it_is_still_of_the_fixed_form(turn, data):
    _, context = turn
    source = OfflineMetaPlanner().write(context).allocation
    assume(source.strip())
    assert is_trusted(source, ALLOCATION_API)
    changed = mutated(source, data)
    if is_trusted(changed, ALLOCATION_API):
        assert canonical(changed) == changed  # only ever another program of the same form
    assert not is_trusted(changed, SELECTION_API)
    assert not is_trusted(source, [*ALLOCATION_API, "ask"])  # another API: not the planner's


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_an_altered_selection_is_never_trusted(data):
    strategy = offline_strategy()
    assert is_trusted(strategy, SELECTION_API)
    changed = mutated(strategy, data)
    assume(changed != strategy)
    assert not is_trusted(changed, SELECTION_API)
    assert not is_trusted(strategy, ALLOCATION_API)


@pytest.mark.parametrize(
    "source",
    [
        'assign(1, "H")\nwhile True:\n    pass\n',  # of the form but for one line
        'assign(1, "H")  \n',
        'assign(01, "H")\n',
        'assign(1, "H")\n\n',
        'assign(1,"H")\n',
        "assign(1, 'H')\n",
        'assign(1, "H")',  # no newline at the end
        'assign(1, "X")\n',
        'assign(1, "H") # note\n',
        'assign(٣, "H")\n',  # a digit, but not an ASCII one
        'assign(0, "H")\n',
        'untie(1, "H")\n',
        "at_most(2, 'H')\n",
    ],
)
def test_anything_not_of_the_fixed_form_is_not_trusted(source):
    assert not is_trusted(source, ALLOCATION_API)


def test_an_untrusted_program_never_runs_in_process(monkeypatch, sandbox):
    ran_here: list[str] = []

    def refuse(source, *args, **kwargs):
        ran_here.append(source)
        raise AssertionError("an untrusted program ran in the planner's process")

    # The parent's copy of the worker's function; the worker (a fresh spawn) has its own.
    monkeypatch.setattr(sandbox_module, "execute", refuse)
    with TrustedRunner(Sandbox(timeout_s=0.3)) as runner:
        inputs = {"heard": None, "next_step": 1}
        looping = 'assign(1, "H")\nwhile True:\n    pass\n'
        with pytest.raises(ProgramFault, match="timed out"):  # only the worker has a clock
            runner.run(looping, inputs, ALLOCATION_API)
        assert runner.run('assign(1, "H")  \n', inputs, ALLOCATION_API) == [
            Call("assign", (1, "H"))
        ]
        strategy = offline_strategy() + "\n"
        with pytest.raises(ProgramError):  # without its inputs, in the worker
            runner.run(strategy, {}, SELECTION_API)
        assert (runner.in_process, runner.sandboxed) == (0, 3)
        assert runner.worker_pid is not None
        with pytest.raises(AssertionError, match="ran in the planner's process"):
            runner.run('assign(1, "H")\n', inputs, ALLOCATION_API)  # the patch does bite
    assert ran_here == ['assign(1, "H")\n']


def test_sandbox_all_sends_even_the_offline_programs_to_the_worker(monkeypatch):
    monkeypatch.setattr(sandbox_module, "execute", None)  # in process, this would fail
    with TrustedRunner(sandbox_all=True) as runner:
        calls = runner.run('assign(2, "H")\n', {"heard": None, "next_step": 1}, ALLOCATION_API)
        assert calls == [Call("assign", (2, "H"))]
        assert (runner.in_process, runner.sandboxed) == (0, 1)
        assert runner.worker_pid is not None


def test_the_environment_variable_forces_the_sandbox_everywhere_the_default_is_built(
    monkeypatch,
):
    task = TASKS["pour_package"]

    def sandbox_all(policy: MicobotPolicy) -> bool:
        runner = policy.planner.runner
        assert isinstance(runner, TrustedRunner)
        return runner.sandbox_all

    monkeypatch.delenv(SANDBOX_ALL_VARIABLE, raising=False)
    assert not sandbox_all_requested()
    assert not program_runner(offline_meta=True).sandbox_all
    assert program_runner(offline_meta=False).sandbox_all  # a language model's programs
    assert not sandbox_all(MicobotPolicy(task))
    # A meta-planner other than the offline one: every program to the worker.
    assert sandbox_all(MicobotPolicy(task, meta=OfflineMetaPlanner()))
    for value in ("1", "yes", "TRUE", " on "):
        monkeypatch.setenv(SANDBOX_ALL_VARIABLE, value)
        assert program_runner(offline_meta=True).sandbox_all
        assert sandbox_all(MicobotPolicy(task))
    for value in ("0", "no", "", "off"):
        assert not sandbox_all_requested({SANDBOX_ALL_VARIABLE: value})
    monkeypatch.setenv(SANDBOX_ALL_VARIABLE, "sometimes")
    with pytest.raises(MicobotError, match=f"{SANDBOX_ALL_VARIABLE}='sometimes'.*set it to 1"):
        program_runner(offline_meta=True)


def play(runner, task_name: str, p_help: float, mood: Mood, seed: int):
    task = TASKS[task_name]
    person = make_person("calibrated", HumanProfile(p_help=p_help, mood=mood))
    world = Collaboration(task, layout_task(task), person)
    return run_episode(world, MicobotPolicy(task, runner=runner), seed)


def test_whole_episodes_are_the_same_and_no_worker_starts_when_every_program_is_trusted(sandbox):
    before = {c.pid for c in multiprocessing.active_children()}
    trusted = TrustedRunner(Sandbox())
    cases = [
        (name, p, mood, seed)
        for name in ("pour_package", "assemble_car", "serve_dinner")
        for p, mood, seed in (
            (0.0, Mood.NEGATIVE, 3),
            (0.7, Mood.POSITIVE, 5),
            (0.3, Mood.POSITIVE, 8),
        )
    ]
    for case in cases:
        here = play(trusted, *case)
        there = play(sandbox, *case)
        assert here.summary == there.summary
        assert here.dialog() == there.dialog()
        assert here.events == there.events
    assert trusted.sandboxed == 0
    assert trusted.in_process > 4 * len(cases)
    assert trusted.worker_pid is None
    started = {c.pid for c in multiprocessing.active_children()} - before
    assert started <= {sandbox.worker_pid}  # the reference's worker, no other


def test_ctrl_c_stops_the_command_in_process_but_is_a_fault_in_the_worker():
    limits = Limits(64 << 20, 2, 10, 1000, 4000, 10)
    loop = "while True:\n    pass\n"
    for interruptible in (True, False):
        timer = threading.Timer(0.05, _thread.interrupt_main)
        timer.start()
        try:
            if interruptible:  # how run_in_process calls it
                with pytest.raises(KeyboardInterrupt):
                    execute(loop, {}, [], limits, interruptible=True)
            else:  # the worker's way: Ctrl-C reaches the worker's process group too
                assert execute(loop, {}, [], limits)[::2] == ("fault", "KeyboardInterrupt")
        finally:
            timer.join()


def test_bench_workers_run_the_offline_programs_in_process_and_a_language_models_in_the_worker():
    from micobot import bench
    from micobot.bench import sweep

    offline, llm = sweep._runner(True), sweep._runner(False)
    assert not offline.sandbox_all
    assert llm.sandbox_all
    assert offline.sandbox is llm.sandbox is sweep._sandbox()  # one worker at most
    (job,) = bench.plan_sweep(["pour_package"], ["micobot"], ["negative"], [0.3], 1)
    ran, sent = offline.in_process, offline.sandboxed
    bench.sweep.run_job(job)
    assert offline.in_process > ran
    assert offline.sandboxed == sent
