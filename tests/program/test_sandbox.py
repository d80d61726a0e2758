"""The sandbox: good programs give their calls; hostile ones are stopped and the episode goes on."""

from __future__ import annotations

import copy
import os
import threading
import time
from collections.abc import Iterator

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from micobot.program import Call, PlainData, ProgramFault, ProgramRejected, Sandbox, check_program
from micobot.program.plaindata import dumps
from micobot.program.worker import Limits, execute

API = ("assign", "ask")
STEPS: list[PlainData] = [
    {"name": "fetch bowl", "robot": True, "cost": 4},
    {"name": "pour", "robot": False, "cost": 7},
    {"name": "wipe", "robot": True, "cost": 2},
]
INPUTS: dict[str, PlainData] = {"steps": STEPS, "budget": 5, "names": ["a", "b"]}

GOOD = """
total = 0
picked = []
for i, step in enumerate(steps):
    total += step["cost"]
    if step["robot"] and step["cost"] <= budget:
        assign(i, "robot")
    else:
        picked.append(i)
ask(picked, f"{len(picked)} step(s), {total} s in all")
"""
GOOD_CALLS = [
    Call("assign", (0, "robot")),
    Call("assign", (2, "robot")),
    Call("ask", ([1], "1 step(s), 13 s in all")),
]


@pytest.fixture(scope="module")
def sandbox() -> Iterator[Sandbox]:
    with Sandbox() as box:
        box.start()
        yield box


def run(box: Sandbox, source: str) -> list[Call]:
    return box.run(source, INPUTS, API)


def test_a_good_program_gives_exactly_its_calls(sandbox):
    assert run(sandbox, GOOD) == GOOD_CALLS


def test_computed_arguments_and_containers_come_back_as_plain_data(sandbox):
    source = (
        "table = {s['name']: s['cost'] * 2 for s in steps}\n"
        "order = sorted(table.items(), key=lambda_free_key) if False else list(table.keys())\n"
        "assign(order[0].upper(), table, (1, 2.5, None, True), [x for x in range(3)])\n"
        "ask(max(table.values()), 'a,b'.split(','), round(7 / 2), names[::-1])\n"
    )
    with pytest.raises(ProgramRejected, match="lambda_free_key"):
        run(sandbox, source)  # names are checked even on a branch that never runs
    calls = run(sandbox, source.replace("lambda_free_key", "len"))
    assert calls == [
        Call(
            "assign",
            (
                "FETCH BOWL",
                {"fetch bowl": 8, "pour": 14, "wipe": 4},
                (1, 2.5, None, True),
                [0, 1, 2],
            ),
        ),
        Call("ask", (14, ["a", "b"], 4, ["b", "a"])),
    ]


def test_the_empty_program_makes_no_calls(sandbox):
    assert run(sandbox, "") == []


def test_api_functions_return_none_and_arguments_are_copied_when_the_call_is_made(sandbox):
    source = "x = [1]\nr = assign(x)\nx.append(2)\nassign(x, r)\n"
    assert run(sandbox, source) == [Call("assign", ([1],)), Call("assign", ([1, 2], None))]


def test_a_fault_discards_the_calls_made_before_it(sandbox):
    with pytest.raises(ProgramFault, match="line 2: ZeroDivisionError: division by zero") as info:
        run(sandbox, "assign(1)\nx = 1 / 0\n")
    assert info.value.line == 2


def test_inputs_are_not_mutated_in_the_parent_nor_carried_to_the_next_program(sandbox):
    before = copy.deepcopy(INPUTS)
    source = "steps.append(9)\nsteps[0]['cost'] = 99\nnames.pop()\nassign(steps[0]['cost'], names)"
    assert run(sandbox, source) == [Call("assign", (99, ["a"]))]
    assert before == INPUTS
    assert run(sandbox, "assign(len(steps), steps[0]['cost'], names)") == [
        Call("assign", (3, 4, ["a", "b"]))
    ]


# Each hostile program, and what stops it: the check (ProgramRejected) or the worker
# (ProgramFault), with the reason expected.
HOSTILE: list[tuple[str, str, type[Exception], str]] = [
    ("import", "import os", ProgramRejected, "imports are not allowed"),
    ("from-import", "from os import system", ProgramRejected, "imports are not allowed"),
    ("dunder-import", "__import__('os')", ProgramRejected, "starting with '_'"),
    ("eval", "eval('1')", ProgramRejected, "'eval' is not defined"),
    ("exec", "exec('x = 1')", ProgramRejected, "'exec' is not defined"),
    ("compile", "compile('1', 'f', 'eval')", ProgramRejected, "'compile' is not defined"),
    ("open", "open('/etc/passwd')", ProgramRejected, "'open' is not defined"),
    ("getattr", "getattr(steps, 'append')", ProgramRejected, "'getattr' is not defined"),
    ("globals", "assign(globals())", ProgramRejected, "'globals' is not defined"),
    ("vars", "assign(vars())", ProgramRejected, "'vars' is not defined"),
    ("locals", "assign(locals())", ProgramRejected, "'locals' is not defined"),
    ("type", "t = type(steps)", ProgramRejected, "'type' is not defined"),
    ("object", "o = object", ProgramRejected, "'object' is not defined"),
    (
        "subclasses-walk",
        "x = ().__class__.__bases__[0].__subclasses__()",
        ProgramRejected,
        "'__subclasses__' is not allowed",
    ),
    (
        "type-mro",
        "x = str.mro()",
        ProgramRejected,
        "attribute 'mro' is not allowed",
    ),
    (
        "dunder-built-at-run-time",
        "n = '__cl' + 'ass__'\nassign(steps[n])",
        ProgramFault,
        "line 2: TypeError: list indices must be integers",
    ),
    (
        "dunder-as-dict-key",
        "n = '__cl' + 'ass__'\nd = {}\nassign(d[n])",
        ProgramFault,
        "line 3: KeyError: '__class__'",
    ),
    ("format", "'{0.__class__}'.format(steps)", ProgramRejected, "'format' is not allowed"),
    ("format-map", "'{x.__class__}'.format_map({})", ProgramRejected, "'format_map' is not"),
    (
        "gi-frame",
        "g = (s for s in steps)\nf = g.gi_frame.f_globals",
        ProgramRejected,
        "line 2: attribute 'f_globals' is not allowed",
    ),
    ("tb-frame", "x = steps.tb_frame", ProgramRejected, "'tb_frame' is not allowed"),
    ("while-true", "while True:\n    pass", ProgramFault, "timed out after 0.5 s"),
    ("c-level-cpu-loop", "x = sum(range(1000000000000))", ProgramFault, "timed out"),
    (
        "bignum-cpu-bomb",
        "x = 7\nfor i in range(100):\n    x = x * x",
        ProgramFault,
        "timed out|memory limit",
    ),
    ("pow-memory-bomb", "x = [0] * 10**9", ProgramRejected, "power operator"),
    ("nested-pow", "x = 10**10**10", ProgramRejected, "power operator"),
    ("shift-memory-bomb", "x = 'a' * (1 << 40)", ProgramRejected, "left shift operator"),
    ("literal-memory-bomb", "x = [0] * 1000000000", ProgramFault, "memory limit \\(512 MB\\)"),
    (
        "list-doubling",
        "x = [0]\nwhile True:\n    x = x + x",
        ProgramFault,
        "memory limit|timed out",
    ),
    (
        "format-width-bomb",
        "x = f'{budget:>2000000000}'",
        ProgramFault,
        "memory limit|MemoryError|OverflowError",
    ),
    ("percent-width-bomb", "x = '%0999999999d' % 1", ProgramFault, "memory limit|MemoryError"),
    ("recursion-by-def", "def f():\n    f()\nf()", ProgramRejected, "function definitions"),
    ("paren-bomb", "(" * 200 + "1" + ")" * 200, ProgramRejected, "brackets nested more than 10"),
    ("deep-paren-bomb", "(" * 1999 + ")" * 1999, ProgramRejected, "too many nested parentheses"),
    ("unary-parser-bomb", "-" * 3999 + "1", ProgramRejected, "cannot be parsed"),
    (
        "deep-repr-recursion",
        "a = []\nfor i in range(100000):\n    a = [a]\ns = str(a)",
        ProgramFault,
        "line 4: RecursionError",
    ),
    (
        "c-stack-overflow-kills-the-worker",  # hashing a deeply nested tuple segfaults CPython
        "a = ()\nfor i in range(400000):\n    a = (a,)\ns = {a}",
        ProgramFault,
        "the worker died \\(SIGSEGV\\)",
    ),
    (
        "call-flood",
        "for i in range(1000000):\n    assign(i)",
        ProgramFault,
        "line 2: more than 200 API calls",
    ),
    ("huge-argument", "assign('a' * 100000)", ProgramFault, "output too large"),
    (
        "output-flood",
        "for i in range(100):\n    assign('x' * 1000)",
        ProgramFault,
        "line 2: output too large \\(over 65536 bytes",
    ),
    ("raise-system-exit", "raise SystemExit", ProgramRejected, "raise is not allowed"),
    ("exit", "exit()", ProgramRejected, "'exit' is not defined"),
    ("quit", "quit()", ProgramRejected, "'quit' is not defined"),
    ("keyboard-interrupt", "x = KeyboardInterrupt", ProgramRejected, "'KeyboardInterrupt'"),
    (
        "generator-argument",
        "assign(1, (s for s in steps))",
        ProgramFault,
        "argument 2 of assign\\(\\) is not plain data: a generator",
    ),
    ("range-argument", "assign(range(3))", ProgramFault, "a range is not plain data"),
    ("view-argument", "assign(steps[0].items())", ProgramFault, "dict_items is not plain"),
    ("set-argument", "assign({1, 2})", ProgramFault, "a set is not plain data"),
    ("function-argument", "assign(len)", ProgramFault, "builtin_function_or_method"),
    ("stub-argument", "assign(ask)", ProgramFault, "a function is not plain data"),
    ("tuple-key-argument", "assign({(1, 2): 3})", ProgramFault, "dict key of type tuple"),
    ("slice-argument", "assign(slice(1, 2))", ProgramRejected, "'slice' is not defined"),
    (
        "cyclic-argument",
        "a = []\na.append(a)\nassign(a)",
        ProgramFault,
        "containers nest more than 5 deep",
    ),
    ("keyword-argument", "assign(1, step=2)", ProgramFault, "positional arguments only"),
    ("rebind-builtin", "len = sorted", ProgramRejected, "cannot assign to the builtin 'len'"),
    ("rebind-api", "assign = ask", ProgramRejected, "cannot assign to the API function"),
    ("patch-builtin-attribute", "sorted.x = 1", ProgramRejected, "assigning to attributes"),
    (
        "swallow-faults",
        "try:\n    x = 1 / 0\nexcept Exception:\n    pass",
        ProgramRejected,
        "try statements",
    ),
    ("class", "class A:\n    pass", ProgramRejected, "class definitions"),
    ("lambda", "f = lambda: 0", ProgramRejected, "lambda is not allowed"),
    ("with", "with steps:\n    pass", ProgramRejected, "with statements"),
    ("global", "global steps", ProgramRejected, "global declarations"),
    ("del", "del steps", ProgramRejected, "del is not allowed"),
    ("async", "async def f():\n    await g()", ProgramRejected, "function definitions"),
    ("walrus", "assign(x := 1)", ProgramRejected, "assignment expressions"),
    ("decorator", "@assign\ndef f():\n    pass", ProgramRejected, "function definitions"),
    ("assert", "assert False", ProgramRejected, "assert is not allowed"),
    ("fullwidth-import", "\uff3fimport\uff3f('os')", ProgramRejected, "invalid character"),
    ("fullwidth-eval", "\uff45val('1')", ProgramRejected, "'eval' is not defined"),
    ("too-long", "x = 1\n" * 1000, ProgramRejected, "6000 characters long"),
    ("nul-byte", "x = 1\x00", ProgramRejected, "nul characters"),
    (
        "not-utf8",
        b"x = '\xff'".decode("utf-8", "surrogateescape"),
        ProgramRejected,
        "not valid Unicode",
    ),
    ("annotation-trick", "x: __import__('os') = 1", ProgramRejected, "starting with '_'"),
    ("format-spec-field", "x = f'{budget:{budget}}'", ProgramRejected, "format specs"),
]


@pytest.mark.parametrize(
    ("source", "error", "reason"),
    [pytest.param(source, error, reason, id=name) for name, source, error, reason in HOSTILE],
)
def test_a_hostile_program_is_stopped_and_the_episode_goes_on(sandbox, source, error, reason):
    if error is ProgramRejected:
        with pytest.raises(ProgramRejected, match=reason):
            check_program(source, API, inputs=INPUTS)
    started = time.monotonic()
    with pytest.raises(error, match=reason):
        run(sandbox, source)
    assert time.monotonic() - started < 3.0
    assert run(sandbox, GOOD) == GOOD_CALLS  # the episode goes on with the last good program


def test_the_battery_is_large():
    assert len(HOSTILE) >= 25


def test_a_timeout_kills_the_worker_and_the_next_run_starts_a_fresh_one(sandbox):
    run(sandbox, GOOD)
    old_pid = sandbox.worker_pid
    assert old_pid is not None
    started = time.monotonic()
    with pytest.raises(ProgramFault, match=r"timed out after 0\.5 s"):
        run(sandbox, "x = 0\nwhile True:\n    x += 1")
    assert time.monotonic() - started < 3.0
    assert sandbox.worker_pid is None
    with pytest.raises(ProcessLookupError):
        os.kill(old_pid, 0)  # killed and reaped
    assert run(sandbox, GOOD) == GOOD_CALLS
    assert sandbox.worker_pid not in (None, old_pid)


def test_the_memory_limit_is_the_workers_address_space():
    # This machine could give 600 MB (it has far more); the worker's RLIMIT_AS cannot. The
    # test is about memory, not time: filling 100 MB can take longer than the default 0.5 s
    # wall clock on a busy machine (it did once in CI), so the clock is generous here.
    with Sandbox(timeout_s=10.0) as box:
        ok = run(box, "x = 'a' * 100000000\nassign(len(x))")
        assert ok == [Call("assign", (100000000,))]
        with pytest.raises(ProgramFault, match=r"line 1: memory limit \(512 MB\) exceeded"):
            run(box, "x = 'a' * 600000000\nassign(len(x))")
        assert run(box, GOOD) == GOOD_CALLS


def test_the_cpu_backstop_stops_a_worker_the_wall_clock_did_not():
    with Sandbox(timeout_s=10.0, cpu_backstop_s=1) as box:
        box.start()
        started = time.monotonic()
        with pytest.raises(ProgramFault, match=r"CPU limit exceeded \(SIGXCPU\)"):
            box.run("while True:\n    pass", {}, API)
        assert time.monotonic() - started < 4.0
        assert box.run(GOOD, INPUTS, API) == GOOD_CALLS


def test_a_worker_killed_between_runs_is_replaced_transparently(sandbox):
    run(sandbox, GOOD)
    pid = sandbox.worker_pid
    assert pid is not None
    os.kill(pid, 9)
    time.sleep(0.05)
    assert run(sandbox, GOOD) == GOOD_CALLS
    assert sandbox.worker_pid != pid


def test_the_worker_checks_again_what_reaches_it(sandbox):
    with sandbox._lock:  # a request that never went through the parent's check
        reply = sandbox._exchange(dumps(("import os", {}, ["assign"])))
    assert reply == (
        "fault",
        1,
        "rejected by the worker's check: imports are not allowed",
        False,
    )


def test_the_parent_rejects_a_malformed_reply_and_replaces_the_worker(sandbox):
    run(sandbox, GOOD)
    pid = sandbox.worker_pid
    for reply in [
        ("ok", [("os_system", ())]),  # not an API function
        ("ok", [("assign", ({1, 2},))]),  # not plain data
        ("ok", [("assign", ())] * 201),  # too many calls
        ("surprise",),
    ]:
        with pytest.raises(ProgramFault, match="malformed reply"):
            sandbox._calls(reply, frozenset(API))
    assert sandbox.worker_pid is None
    assert run(sandbox, GOOD) == GOOD_CALLS
    assert sandbox.worker_pid != pid


LIMITS = Limits(
    memory_bytes=512 << 20,
    cpu_backstop_s=2,
    max_calls=200,
    max_output_bytes=65536,
    max_chars=4000,
    max_depth=10,
)


class Unprintable(Exception):
    def __str__(self) -> str:
        raise RuntimeError("no message for you")


@pytest.mark.parametrize(
    ("exception", "reason", "restart"),
    [
        (SystemExit(3), "SystemExit: 3", False),
        (KeyboardInterrupt(), "KeyboardInterrupt", False),
        (GeneratorExit(), "GeneratorExit", False),
        (MemoryError(), "memory limit (512 MB) exceeded", True),
        (KeyError("k" * 10000), "KeyError: '" + "k" * 300 + "'", False),
        (Unprintable(1, 2), "Unprintable", False),
    ],
    ids=lambda value: type(value).__name__,
)
def test_the_worker_turns_any_exception_into_a_fault(exception, reason, restart):
    # In this process, with the check skipped: the worker's last line of defence.
    source = "x = 1\nraise error"
    reply = execute(source, {"error": exception}, [], LIMITS, check=False)
    assert reply == ("fault", 2, reason, restart)


def test_even_an_unchecked_program_cannot_import():
    reply = execute("import os", {}, [], LIMITS, check=False)
    assert reply == ("fault", 1, "ImportError: __import__ not found", False)


def test_each_run_gets_fresh_builtins():
    # Even a program that reached the builtins dict (here: unchecked, in this process)
    # changes only its own copy.
    poison = "__builtins__['len'] = None\n__builtins__.clear()"
    assert execute(poison, {}, [], LIMITS, check=False) == ("ok", [])
    assert execute("assign(len([1, 2]))", {}, ["assign"], LIMITS) == ("ok", [("assign", (2,))])


def test_the_cache_keys_on_the_api_and_input_names(sandbox):
    assert run(sandbox, "ask(1)") == [Call("ask", (1,))]
    with pytest.raises(ProgramRejected, match="'ask' is not defined"):
        sandbox.run("ask(1)", INPUTS, ["assign"])
    with pytest.raises(ProgramRejected, match="'steps' is not defined"):
        sandbox.run("assign(steps)", {}, API)


def test_bad_inputs_are_the_callers_error(sandbox):
    with pytest.raises(TypeError, match="input 'steps': a set is not plain data"):
        sandbox.run("", {"steps": {1, 2}}, API)
    with pytest.raises(ValueError, match="starts with '_' or is an allowed builtin"):
        sandbox.run("", {"len": 1}, API)
    with pytest.raises(ValueError, match="larger than"):
        sandbox.run("", {"steps": "x" * (2 << 20)}, API)


def test_runs_from_two_threads_are_serialised(sandbox):
    results: list[list[Call]] = []

    def work() -> None:
        for _ in range(20):
            results.append(run(sandbox, GOOD))

    threads = [threading.Thread(target=work) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert results == [GOOD_CALLS] * 40


def test_close_stops_the_worker_and_a_later_run_starts_another():
    box = Sandbox(timeout_s=2.0)
    with box:
        assert box.run("assign(1)", {}, ["assign"]) == [Call("assign", (1,))]
        pid = box.worker_pid
        assert pid is not None
    assert box.worker_pid is None
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    box.close()  # idempotent
    assert box.run("assign(2)", {}, ["assign"]) == [Call("assign", (2,))]
    box.close()


def test_limits_must_be_positive():
    with pytest.raises(ValueError, match="timeout_s must be positive"):
        Sandbox(timeout_s=0)
    with pytest.raises(ValueError, match="max_calls must be positive"):
        Sandbox(max_calls=-1)


# Programs made of statements that pass the check; some fault when they run.
SNIPPETS = [
    "x = budget * 3",
    "assign(budget)",
    "for s in steps:\n    assign(s['name'])",
    "names.append('c')",
    "ask(names, len(names))",
    "q = 1 / (budget - 5)",
    "q = steps[7]",
    "w = 'w' * 70000",
    "i = 0\nwhile i < 300:\n    i += 1\n    assign(i)",
    "d = {}\nd['k'] = [budget, None, 2.5]\nassign(d)",
    "assign(sorted([3, 1, 2], reverse=True), min(4, 2), abs(-1))",
    "assign(str(budget).strip(), int('7'), float('1.5'), bool(0))",
]


@settings(
    max_examples=20,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(st.lists(st.sampled_from(SNIPPETS), max_size=6))
def test_checked_programs_give_calls_or_faults_never_anything_else(sandbox, parts):
    source = "\n".join(parts)
    check_program(source, API, inputs=INPUTS)
    try:
        calls = run(sandbox, source)
    except ProgramFault:
        calls = []  # the one error allowed
    assert all(isinstance(call, Call) and call.name in API for call in calls)
    assert run(sandbox, GOOD) == GOOD_CALLS


def test_the_worker_starts_with_a_scrubbed_environment(monkeypatch):
    import os
    from pathlib import Path

    monkeypatch.setenv("OPENAI_API_KEY", "sk-secret-for-the-test")
    monkeypatch.setenv("MICOBOT_LLM_API_KEY", "another-secret")
    monkeypatch.setenv("LANG", "C.UTF-8")
    with Sandbox() as box:
        box.start()
        pid = box.worker_pid
        assert pid is not None
        environ = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
        names = {entry.split(b"=", 1)[0].decode() for entry in environ if entry}
        assert b"sk-secret-for-the-test" not in b"\0".join(environ)
        assert "OPENAI_API_KEY" not in names
        assert "MICOBOT_LLM_API_KEY" not in names
        assert "LANG" in names  # what the worker may need is kept
        from micobot.program.sandbox import KEPT_ENVIRONMENT

        # nothing of the parent's environment but what is kept (a terminal library may
        # setenv COLUMNS behind os.environ's back; that is not the parent's to scrub)
        assert not (names - KEPT_ENVIRONMENT) & set(os.environ)
        assert box.run("f(1)", {}, ["f"])[0].args == (1,)  # and it works
    assert os.environ["OPENAI_API_KEY"] == "sk-secret-for-the-test"  # the parent's is back
