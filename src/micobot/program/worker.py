"""The sandbox's worker process: its request loop, limits, code cache and recording stubs.

:class:`~micobot.program.sandbox.Sandbox`, in the parent, starts a ``spawn`` process whose
target is :func:`serve`. This module is what runs in that process, with the allow-list
and the plain-data codec that both sides use. The two sides speak plain data over a pipe:

- the worker sends ``("ready",)`` once its limits are set;
- each request is ``(source, inputs, api)``: a program, its inputs (a dict) and the list
  of API function names;
- each reply is ``("ok", [(name, args), ...])``, the calls in order, or
  ``("fault", line, reason, restart)``, where ``restart`` asks for a fresh worker (after a
  memory fault, say); the worker then exits. It exits too when the pipe closes or a
  request is malformed.

A spawned worker imports this module, and with it the packages ``micobot`` and
``micobot.program``, whose ``__init__`` modules import what they export only on first use.
This module imports the standard library, the allow-list, the plain-data codec and
:mod:`micobot.processes` (the worker ends itself when its parent is gone), nothing else:
a worker holds no numpy, pydantic or yaml, unless its parent's main module imports
them, since a ``spawn`` child reruns that module first (docs/performance.md has the
worker's memory both ways).
"""

from __future__ import annotations

import ast
import builtins
import gc
import resource
import warnings
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from multiprocessing.connection import Connection
from types import CodeType, TracebackType
from typing import TypeAlias, TypeVar

from micobot.errors import ProgramRejected
from micobot.processes import die_with_parent
from micobot.program.allowlist import ALLOWED_BUILTINS, FILENAME, check_program
from micobot.program.plaindata import (
    ByteBudget,
    NotPlainData,
    PlainData,
    TooLarge,
    dumps,
    loads,
    plain_copy,
)

__all__ = ["CACHE_SIZE", "REASON_CHARS", "Limits", "Reply", "execute", "remember", "serve"]

CACHE_SIZE = 256
"""How many programs are remembered as checked (in the parent) and compiled (here)."""

REASON_CHARS = 300
"""The longest reason a fault gives (the parent cuts longer ones from a misbehaving worker)."""

Reply: TypeAlias = (
    tuple[str, int | None, str, bool] | tuple[str, list[tuple[str, tuple[PlainData, ...]]]]
)
"""``("fault", line, reason, restart)`` or ``("ok", [(name, args), ...])``."""

_BUILTINS = tuple((name, getattr(builtins, name)) for name in sorted(ALLOWED_BUILTINS))
_CodeKey: TypeAlias = tuple[str, tuple[str, ...], tuple[str, ...]]
_K = TypeVar("_K")
_V = TypeVar("_V")


@dataclass(frozen=True)
class Limits:
    """What the worker enforces itself (the parent enforces the wall clock)."""

    memory_bytes: int
    cpu_backstop_s: int
    max_calls: int
    max_output_bytes: int
    max_chars: int
    max_depth: int


class _Abort(Exception):
    """Raised by an API stub to end the program with a reason of its own."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def serve(conn: Connection, limits: Limits) -> None:
    """Serve requests until the parent closes the pipe or a fault calls for a fresh worker.

    The target of the worker process.
    """
    warnings.simplefilter("ignore")  # compiling programs must not write to stderr
    die_with_parent()  # a parent killed with SIGKILL never closes the pipe for us
    cpu_hard = _limit_resources(limits)
    gc.freeze()  # the imports are permanent: keep collections down to what programs made
    compiled: dict[_CodeKey, CodeType] = {}
    conn.send_bytes(dumps(("ready",)))
    while True:
        try:
            request = loads(conn.recv_bytes())
        except (EOFError, OSError, NotPlainData):
            return
        if type(request) is not tuple or len(request) != 3:
            return
        source, inputs, api = request
        if type(source) is not str or type(inputs) is not dict or type(api) is not list:
            return
        _set_cpu_backstop(limits.cpu_backstop_s, cpu_hard)
        reply = execute(source, inputs, api, limits, compiled)
        conn.send_bytes(dumps(reply))
        if reply[-1] is True:  # a fault that calls for a fresh worker
            return


def _limit_resources(limits: Limits) -> int:
    """Limit the worker's address space; no core files. Returns the CPU hard limit."""
    _, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = limits.memory_bytes if hard == resource.RLIM_INFINITY else min(hard, limits.memory_bytes)
    resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    return resource.getrlimit(resource.RLIMIT_CPU)[1]


def _set_cpu_backstop(seconds: int, hard: int) -> None:
    """Let the coming program use ``seconds`` more CPU time (the limit is per process)."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    soft = int(usage.ru_utime + usage.ru_stime) + seconds + 1
    if hard != resource.RLIM_INFINITY:
        soft = min(soft, hard)
    resource.setrlimit(resource.RLIMIT_CPU, (soft, hard))


def execute(
    source: str,
    inputs: Mapping[str, PlainData],
    api: Collection[str],
    limits: Limits,
    compiled: dict[_CodeKey, CodeType] | None = None,
    *,
    check: bool = True,
    interruptible: bool = False,
) -> Reply:
    """Run one program with fresh globals; the reply is plain data.

    The worker runs every program through this function, and so does the parent for the
    project's own programs (:meth:`~micobot.program.sandbox.Sandbox.run_in_process`), so
    both give the same reply for the same program and inputs.

    Args:
        source: The program.
        inputs: Its inputs (the worker's own copies).
        api: The API function names.
        limits: The limits.
        compiled: Code already checked and compiled, by program, API and input names.
        check: ``False`` skips the check, only to test the worker's own containment.
        interruptible: Let :class:`KeyboardInterrupt` through rather than make it a fault:
            in the parent's own process Ctrl-C must stop the command, not one program.

    Returns:
        ``("ok", [(name, args), ...])`` or ``("fault", line, reason, restart)``, where
        ``restart`` asks the parent for a fresh worker (after a memory fault).
    """
    recorder = _Recorder(limits.max_calls, limits.max_output_bytes)
    try:
        code = _compile(source, inputs, api, limits, compiled, check)
        namespace: dict[str, object] = {"__builtins__": dict(_BUILTINS)}
        namespace.update(inputs)
        namespace.update((name, recorder.stub(name)) for name in api)
        exec(code, namespace)
    except ProgramRejected as exc:
        return ("fault", exc.line, f"rejected by the worker's check: {exc.reason}", False)
    except MemoryError as exc:
        limit = f" ({limits.memory_bytes // (1024 * 1024)} MB)"
        return ("fault", _program_line(exc.__traceback__), f"memory limit{limit} exceeded", True)
    except _Abort as exc:
        return ("fault", _program_line(exc.__traceback__), exc.reason, False)
    except KeyboardInterrupt as exc:
        if interruptible:
            raise
        return ("fault", _program_line(exc.__traceback__), _describe(exc), False)
    except BaseException as exc:  # SystemExit, KeyboardInterrupt and the rest: all faults
        return ("fault", _program_line(exc.__traceback__), _describe(exc), False)
    return ("ok", recorder.calls)


def _compile(
    source: str,
    inputs: Collection[str],
    api: Collection[str],
    limits: Limits,
    compiled: dict[_CodeKey, CodeType] | None,
    check: bool,
) -> CodeType:
    """Check and compile a program, or reuse its code: code objects are immutable."""
    key = code_key(source, inputs, api)
    code = compiled.get(key) if compiled is not None else None
    if code is None:
        if check:
            tree = check_program(
                source, api, inputs=inputs, max_chars=limits.max_chars, max_depth=limits.max_depth
            )
        else:
            tree = ast.parse(source, FILENAME)
        code = compile(tree, FILENAME, "exec")
        if compiled is not None and check:
            remember(compiled, key, code)
    return code


def code_key(source: str, inputs: Collection[str], api: Collection[str]) -> _CodeKey:
    """What a program's compiled code is kept by in ``compiled``: its source and the names
    of its API functions and inputs."""
    return (source, tuple(sorted(api)), tuple(sorted(inputs)))


def remember(cache: dict[_K, _V], key: _K, value: _V) -> None:
    """Add to a bounded cache (:data:`CACHE_SIZE`), forgetting the oldest entry when full."""
    if len(cache) >= CACHE_SIZE:
        del cache[next(iter(cache))]
    cache[key] = value


class _Recorder:
    """The API stubs of one run and the calls they recorded."""

    def __init__(self, max_calls: int, max_output_bytes: int) -> None:
        self.calls: list[tuple[str, tuple[PlainData, ...]]] = []
        self._max_calls = max_calls
        self._max_output_bytes = max_output_bytes
        self._budget = ByteBudget(max_output_bytes)

    def stub(self, name: str) -> Callable[..., None]:
        """A function that records its positional arguments as a call to ``name``."""

        def api_function(*args: object, **kwargs: object) -> None:
            if kwargs:
                raise _Abort(f"{name}() takes positional arguments only")
            if len(self.calls) >= self._max_calls:
                raise _Abort(f"more than {self._max_calls} API calls")
            copied: list[PlainData] = []
            position = 0
            try:
                self._budget.spend(len(name) + 2)
                for arg in args:
                    position += 1
                    copied.append(plain_copy(arg, self._budget))
            except NotPlainData as exc:
                raise _Abort(f"argument {position} of {name}() is not plain data: {exc}") from None
            except TooLarge:
                raise _Abort(
                    f"output too large (over {self._max_output_bytes} bytes of API arguments)"
                ) from None
            self.calls.append((name, tuple(copied)))

        api_function.__name__ = api_function.__qualname__ = name
        return api_function


def _program_line(tb: TracebackType | None) -> int | None:
    """The line of the innermost frame of the program itself."""
    line = None
    while tb is not None:
        if tb.tb_frame.f_code.co_filename == FILENAME:
            line = tb.tb_lineno
        tb = tb.tb_next
    return line


def _describe(exc: BaseException) -> str:
    """``Type: message``, kept short even when the message would be huge."""
    name = type(exc).__name__
    try:
        if len(exc.args) == 1 and type(exc.args[0]) is str:
            text = exc.args[0][:REASON_CHARS]
            if isinstance(exc, KeyError):
                text = repr(text)
        else:
            text = str(exc)[:REASON_CHARS]
    except BaseException:  # a message that cannot be built must not kill the worker
        text = ""
    return f"{name}: {text}" if text else name
