"""The sandbox every meta-planner program runs in: a persistent, resource-limited worker.

A meta-planner (an LLM or an offline engine) writes a small Python program against a tiny
API; the program's effect is the list of API calls it makes, which :meth:`Sandbox.run`
returns as :class:`Call` values. Two layers contain a program:

1. :func:`~micobot.program.allowlist.check_program`, a static allow-list over its syntax
   tree, applied in the parent before anything is sent and again in the worker.
2. A worker process started with the ``spawn`` context and reused across runs: its address
   space (``RLIMIT_AS``) and CPU time (``RLIMIT_CPU``, a backstop) are limited inside it, a
   wall-clock timeout is enforced from the parent, which kills the worker and starts a
   fresh one on the next run, and only plain data crosses the pipe, checked on both sides.

Each run gets fresh globals: a fresh dict of the allowed builtins, copies of the inputs and
fresh recording stubs for the API functions, so nothing a program does reaches the next.

This module is the parent's side (the timeout, restarts, the check before sending, the
check of each reply); what runs in the worker process is :mod:`micobot.program.worker`,
which imports nothing of this module.

The worker starts with a scrubbed environment: only :data:`KEPT_ENVIRONMENT` (locale, paths,
Python's own settings) is passed on, never an API key or any other secret the parent holds
(before, ``/proc/<worker>/environ`` showed them all). ``multiprocessing`` has no way to give
a child its own environment, so the parent's is narrowed for the moment of the start,
under a lock, and restored at once; a thread of the parent that reads a removed variable
in that moment does not see it.

Limits, honestly: the worker is an ordinary process, not an operating-system sandbox (no
seccomp, no namespaces, and it runs as the parent's user); were the allow-list bypassed, a
program could do what that user can. The allow-list keeps a program away from the
interpreter; the process keeps a runaway program away from the planner.

Trusted programs run without the process. :meth:`Sandbox.run_in_process` runs a program in
the parent through the same check, the same plain-data copies, the worker's own
:func:`~micobot.program.worker.execute` and the same checks of its calls, so it gives the
same calls or the same fault, but without the worker's wall-clock timeout, memory limit
and CPU backstop. Only :class:`~micobot.program.trust.TrustedRunner` calls it, and only
for the offline meta-planner's own programs (the strategy shipped in
``program/offline.yaml``, byte for byte, and allocation lines of its fixed form, matched in
full): code this repository ships, whose cost is bounded by its inputs. For those
programs the boundary is the allow-list and the repository's review, not a process. A
language model's programs, and any program that differs by a byte, still go to the worker;
``MICOBOT_SANDBOX_ALL=1`` sends every program there (see :mod:`micobot.program.trust`).
"""

from __future__ import annotations

import ast
import contextlib
import multiprocessing
import os
import signal
import threading
import weakref
from collections.abc import Collection, Iterator, Mapping
from dataclasses import dataclass
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from types import CodeType, TracebackType

from micobot.errors import ProgramFault, ProgramRejected
from micobot.program.allowlist import FILENAME, check_program
from micobot.program.plaindata import (
    ByteBudget,
    NotPlainData,
    PlainData,
    TooLarge,
    dumps,
    loads,
    plain_copy,
)
from micobot.program.worker import REASON_CHARS, Limits, code_key, execute, remember, serve

__all__ = [
    "KEPT_ENVIRONMENT",
    "Call",
    "PlainData",
    "ProgramFault",
    "ProgramRejected",
    "Sandbox",
    "check_program",
]

KEPT_ENVIRONMENT = frozenset(
    {
        "PATH",
        "HOME",
        "TMPDIR",
        "TZ",
        "LANG",
        "LANGUAGE",
        "LC_ALL",
        "LC_CTYPE",
        "SYSTEMROOT",  # Windows cannot start Python without it
        "PYTHONPATH",
        "PYTHONHOME",
        "PYTHONHASHSEED",
        "PYTHONIOENCODING",
        "PYTHONUTF8",
        "PYTHONDONTWRITEBYTECODE",
    }
)
"""The environment variables a sandbox worker is started with (when the parent has them)."""
_ENVIRONMENT_LOCK = threading.Lock()


@contextlib.contextmanager
def _scrubbed_environment() -> Iterator[None]:
    """The parent's environment narrowed to :data:`KEPT_ENVIRONMENT` inside the block."""
    with _ENVIRONMENT_LOCK:
        removed = {k: v for k, v in os.environ.items() if k not in KEPT_ENVIRONMENT}
        try:
            for key in removed:
                del os.environ[key]
            yield
        finally:
            os.environ.update(removed)


@dataclass(frozen=True)
class Call:
    """One call a program made to an API function.

    Attributes:
        name: The API function.
        args: Its positional arguments, as they were when the call was made.
    """

    name: str
    args: tuple[PlainData, ...]


class Sandbox:
    """Runs checked programs in a persistent worker process with limits.

    The worker is started on the first run (or by :meth:`start`) and reused; a timeout, a
    memory fault or a dead worker discards it, and the next run starts a fresh one, so a
    hostile program costs one fault and the episode goes on. Runs are serialised by a lock:
    use a sandbox from one thread (others wait their turn). :meth:`close` stops the worker;
    so does leaving a ``with`` block. A later run would start a new one.

    Programs passed by the parent's check, and the worker's compiled code, are remembered
    (the last 256), since an episode reruns the same programs; a new program costs about
    a millisecond more than a known one.

    Like any ``spawn`` child, the worker first runs the parent's ``__main__`` module under
    another name, so its ``if __name__ == "__main__":`` block is skipped: a script that
    starts a sandbox must keep its work inside such a block.

    Args:
        timeout_s: Wall-clock seconds a program may run, from the parent's point of view.
        memory_mb: The worker's address-space limit, interpreter included (about 20 MB
            of it is the interpreter and the worker's imports, about 160 MB when the
            parent's main module, which the worker reruns, imports micobot's CLI).
        cpu_backstop_s: CPU seconds per program after which the kernel stops the worker;
            it matters only if the parent cannot enforce the timeout.
        max_calls: The most API calls a program may make.
        max_output_bytes: The most (approximate) bytes of API arguments a program may emit.
        max_input_bytes: The most (approximate) bytes of inputs a run may carry.
        max_chars: The longest program accepted.
        max_depth: The deepest nesting accepted (see ``check_program``).
        start_timeout_s: How long the worker may take to start.

    Raises:
        ValueError: A limit is not positive.
    """

    def __init__(
        self,
        *,
        timeout_s: float = 0.5,
        memory_mb: int = 512,
        cpu_backstop_s: int = 2,
        max_calls: int = 200,
        max_output_bytes: int = 64 * 1024,
        max_input_bytes: int = 1024 * 1024,
        max_chars: int = 4000,
        max_depth: int = 10,
        start_timeout_s: float = 60.0,
    ) -> None:
        given = {
            "timeout_s": timeout_s,
            "memory_mb": memory_mb,
            "cpu_backstop_s": cpu_backstop_s,
            "max_calls": max_calls,
            "max_output_bytes": max_output_bytes,
            "max_input_bytes": max_input_bytes,
            "max_chars": max_chars,
            "max_depth": max_depth,
            "start_timeout_s": start_timeout_s,
        }
        for name, value in given.items():
            if not value > 0:
                raise ValueError(f"Sandbox {name} must be positive, got {value!r}")
        self._timeout_s = timeout_s
        self._start_timeout_s = start_timeout_s
        self._max_input_bytes = max_input_bytes
        self._limits = Limits(
            memory_bytes=memory_mb * 1024 * 1024,
            cpu_backstop_s=cpu_backstop_s,
            max_calls=max_calls,
            max_output_bytes=max_output_bytes,
            max_chars=max_chars,
            max_depth=max_depth,
        )
        # Pickles of plain data stay within a small multiple of the size charged to its budget.
        self._max_reply_bytes = 8 * max_output_bytes + 4096
        self._lock = threading.Lock()
        self._worker: _Worker | None = None
        self._passed: dict[tuple[str, frozenset[str], frozenset[str]], None] = {}
        self._compiled: dict[tuple[str, tuple[str, ...], tuple[str, ...]], CodeType] = {}

    def run(self, source: str, inputs: Mapping[str, PlainData], api: Collection[str]) -> list[Call]:
        """Check and run a program; return the API calls it made, in order.

        Args:
            source: The program.
            inputs: Values bound as variables before it runs; they are copied, so neither
                the program nor the sandbox changes them.
            api: The API functions it may call. In the worker each is a stub that records
                its positional arguments (plain data only) and returns ``None``.

        Returns:
            One :class:`Call` per API call, in the order made.

        Raises:
            ProgramRejected: The program fails ``check_program``; nothing ran.
            ProgramFault: It failed while running: an exception, the timeout, the memory
                limit, too many calls or too much output, a non-data argument, or the worker
                died. Its calls are discarded.
            TypeError: An input is not plain data.
            ValueError: An input or API name is not a plain identifier, names collide, or
                the inputs are too large.
        """
        with self._lock:
            self._check(source, inputs, api)
            api_names = frozenset(api)
            request = dumps((source, self._plain_inputs(inputs), sorted(api_names)))
            return self._calls(self._exchange(request), api_names)

    def run_in_process(
        self, source: str, inputs: Mapping[str, PlainData], api: Collection[str]
    ) -> list[Call]:
        """Check and run a program in this process, as the worker would run it.

        For the project's own programs only (the offline meta-planner's, which
        :class:`~micobot.program.trust.TrustedRunner` recognises): the program passes the
        same check as in :meth:`run`, gets the same plain-data copy of the inputs, runs
        through the worker's own function (:func:`~micobot.program.worker.execute`: fresh
        globals, the recording stubs, the call and output limits) and its calls are checked
        as a worker's reply is, so it gives the same calls or the same fault as :meth:`run`.
        What it lacks is the process: no wall-clock timeout, no memory or CPU limit, and
        the interpreter is the parent's own. Nothing here starts the worker.

        Raises:
            ProgramRejected, ProgramFault, TypeError, ValueError: as :meth:`run`.
        """
        with self._lock:
            tree = self._check(source, inputs, api)
            api_names = frozenset(api)
            plain = self._plain_inputs(inputs)
            if tree is not None:  # checked just now: the worker's function need not again
                key = code_key(source, plain, api_names)
                remember(self._compiled, key, compile(tree, FILENAME, "exec"))
            reply = execute(
                source, plain, sorted(api_names), self._limits, self._compiled, interruptible=True
            )
            return self._calls(reply, api_names, from_worker=False)

    def start(self) -> None:
        """Start the worker now rather than on the first run (it takes a fraction of a second).

        Raises:
            ProgramFault: The worker did not start.
        """
        with self._lock:
            self._live_worker()

    def close(self) -> None:
        """Stop the worker, if one is running."""
        with self._lock:
            self._discard()

    @property
    def worker_pid(self) -> int | None:
        """The worker's process id, or ``None`` while none is running (for logs and tests)."""
        worker = self._worker
        return worker.process.pid if worker is not None and worker.usable() else None

    def __enter__(self) -> Sandbox:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def _check(
        self, source: str, inputs: Mapping[str, PlainData], api: Collection[str]
    ) -> ast.Module | None:
        """``check_program``, remembering what passed: an episode reruns the same programs.
        Returns the syntax tree it checked, or ``None`` for a program that passed before."""
        key = None
        if type(source) is str and not isinstance(api, str):
            with contextlib.suppress(TypeError):  # unhashable names: the check says what is wrong
                key = (source, frozenset(api), frozenset(inputs))
            if key in self._passed:
                return None
        limits = self._limits
        tree = check_program(
            source, api, inputs=list(inputs), max_chars=limits.max_chars, max_depth=limits.max_depth
        )
        if key is not None:
            remember(self._passed, key, None)
        return tree

    def _plain_inputs(self, inputs: Mapping[str, PlainData]) -> dict[str, PlainData]:
        budget = ByteBudget(self._max_input_bytes)
        copies: dict[str, PlainData] = {}
        for name, value in inputs.items():
            try:
                copies[name] = plain_copy(value, budget)
            except NotPlainData as exc:
                raise TypeError(f"input {name!r}: {exc}") from None
            except TooLarge:
                raise ValueError(
                    f"the inputs are larger than {self._max_input_bytes} bytes "
                    f"(at {name!r}); pass less or raise max_input_bytes"
                ) from None
        return copies

    def _live_worker(self) -> _Worker:
        worker = self._worker
        if worker is not None and not worker.usable():
            self._discard()
            worker = None
        if worker is None:
            worker = self._worker = _Worker(self._limits, self._start_timeout_s)
        return worker

    def _discard(self) -> None:
        if self._worker is not None:
            self._worker.stop()
            self._worker = None

    def _exchange(self, request: bytes) -> object:
        worker = self._live_worker()
        try:
            worker.conn.send_bytes(request)
        except OSError:  # it died between runs; the program has not started, so start over
            self._discard()
            worker = self._live_worker()
            try:
                worker.conn.send_bytes(request)
            except OSError as exc:
                self._discard()
                raise ProgramFault(f"the worker could not be reached ({exc})") from None
        try:
            if not worker.conn.poll(self._timeout_s):
                self._discard()
                raise ProgramFault(f"timed out after {self._timeout_s:g} s")
            data = worker.conn.recv_bytes(self._max_reply_bytes)
        except EOFError:
            reason = worker.death()
            self._discard()
            raise ProgramFault(reason) from None
        except OSError as exc:
            self._discard()
            raise ProgramFault(f"the worker's reply could not be read ({exc})") from None
        except ProgramFault:
            raise
        except BaseException:  # interrupted while waiting: the worker's state is unknown
            self._discard()
            raise
        try:
            return loads(data)
        except NotPlainData as exc:
            self._discard()
            raise ProgramFault(f"the worker sent back {exc}") from None

    def _calls(self, reply: object, api: frozenset[str], *, from_worker: bool = True) -> list[Call]:
        """Check a reply as untrusted data and turn it into calls or a fault.

        ``from_worker=False``: the reply of a run in this process, whose faults say nothing
        about the worker (which is left running).
        """
        limits = self._limits
        if type(reply) is tuple and len(reply) == 4 and reply[0] == "fault":
            _, line, reason, restart = reply
            if (line is None or type(line) is int) and type(reason) is str:
                if restart is not False and from_worker:
                    self._discard()
                raise ProgramFault(reason[:REASON_CHARS], line)
        elif type(reply) is tuple and len(reply) == 2 and reply[0] == "ok":
            entries = reply[1]
            if type(entries) is list and len(entries) <= limits.max_calls:
                budget = ByteBudget(limits.max_output_bytes)
                calls: list[Call] = []
                try:
                    for entry in entries:
                        if type(entry) is not tuple or len(entry) != 2:
                            break
                        name, args = entry
                        if type(name) is not str or name not in api or type(args) is not tuple:
                            break
                        budget.spend(len(name) + 2)
                        calls.append(Call(name, tuple(plain_copy(a, budget) for a in args)))
                    else:
                        return calls
                except (NotPlainData, TooLarge):
                    pass
        if from_worker:
            self._discard()
        raise ProgramFault("the worker sent back a malformed reply")


class _Worker:
    """One worker process and the parent's end of its pipe."""

    def __init__(self, limits: Limits, start_timeout_s: float) -> None:
        context = multiprocessing.get_context("spawn")
        self.conn, child_conn = context.Pipe(duplex=True)
        self.process = context.Process(
            target=serve,
            args=(child_conn, limits),
            name="micobot-program-sandbox",
            daemon=True,
        )
        self.owner = os.getpid()
        try:
            with _scrubbed_environment():
                self.process.start()
        except BaseException:
            self.conn.close()
            raise
        finally:
            child_conn.close()
        self._finalizer = weakref.finalize(self, _stop, self.process, self.conn, self.owner)
        try:
            ready = self.conn.poll(start_timeout_s) and loads(self.conn.recv_bytes(64)) == (
                "ready",
            )
        except (EOFError, OSError, NotPlainData):
            ready = False
        if not ready:
            reason = self.death()
            self.stop()
            raise ProgramFault(f"the sandbox worker did not start: {reason}")

    def usable(self) -> bool:
        """Whether this process owns the worker and it is alive."""
        return os.getpid() == self.owner and self.process.is_alive()

    def death(self) -> str:
        """Why the worker stopped answering, in words."""
        self.process.join(1.0)
        code = self.process.exitcode
        if code is None:
            return "the worker stopped answering"
        if code >= 0:
            return f"the worker exited with code {code}"
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        if -code == signal.SIGXCPU:
            return f"CPU limit exceeded ({name})"
        return f"the worker died ({name})"

    def stop(self) -> None:
        """Kill the worker and wait for it (idempotent)."""
        self._finalizer()


def _stop(process: BaseProcess, conn: Connection, owner: int) -> None:
    if os.getpid() != owner:  # a forked copy of the parent: the worker is not ours
        return
    conn.close()
    if process.exitcode is None:
        process.kill()
    process.join(5.0)
    if process.exitcode is not None:
        process.close()
