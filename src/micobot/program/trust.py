"""Which programs are the project's own, and the runner that runs those in this process.

The offline meta-planner (:class:`~micobot.program.metaplanner.OfflineMetaPlanner`)
writes two kinds of program, both fixed by this project: the selection strategy shipped
in ``program/offline.yaml``, and allocation lines of one form (``untie(N)``, ``assign(N,
"R")``/``assign(N, "H")``, ``forbid(N, "R")``/``forbid(N, "H")``, ``N`` a positive
integer). :func:`is_trusted` recognises exactly those: a selection program byte for byte
identical to the shipped strategy, or an allocation program each of whose lines matches
that form in full (:data:`TRUSTED_ALLOCATION`, a strict full match), each with its own
API and no other. :class:`TrustedRunner` runs such a program in this process, through the
same allow-list check, plain-data copies, worker function and checks of the output as
the sandbox's worker (:meth:`~micobot.program.sandbox.Sandbox.run_in_process`), so the
calls are the same; everything else (a language model's programs, any program with a
changed byte or line) goes to the sandbox's worker process as before.

The security boundary, honestly: a trusted program runs in the planner's own interpreter,
without the worker's wall-clock timeout or memory limit. That is safe because what it can
do is fixed by this repository: the strategy is code we ship and review (its running time
is linear in its inputs, which the host builds), and the allocation lines make at most
``max_calls`` calls of integers and one-letter strings. Anyone who can change
``offline.yaml`` in the installed package can change the planner itself anyway. Programs
a language model writes never take this path: where the meta-planner is a language model,
the runner is built with ``sandbox_all`` (see :func:`program_runner`), whatever the text.

To send every program to the worker, as before this runner existed, set
``MICOBOT_SANDBOX_ALL=1`` in the environment (read where a front end builds its runner,
:func:`program_runner`: ``bench`` and its workers, ``run``, ``chat``, ``serve``, the study
simulator and :class:`~micobot.robot.MicobotPolicy`'s default), or build
``TrustedRunner(sandbox_all=True)`` (or pass a plain
:class:`~micobot.program.sandbox.Sandbox` as the runner). The worker process starts only
when a program needs it.
"""

from __future__ import annotations

import os
import re
from collections.abc import Collection, Mapping

from micobot.errors import MicobotError
from micobot.program.api import ALLOCATION_API, SELECTION_API
from micobot.program.metaplanner import offline_strategy
from micobot.program.plaindata import PlainData
from micobot.program.sandbox import Call, Sandbox

__all__ = [
    "SANDBOX_ALL_VARIABLE",
    "TRUSTED_ALLOCATION",
    "TrustedRunner",
    "is_trusted",
    "program_runner",
    "sandbox_all_requested",
]

SANDBOX_ALL_VARIABLE = "MICOBOT_SANDBOX_ALL"
"""The environment variable that, set to ``1``, sends every program to the sandbox worker."""

_STEP = r"[1-9][0-9]{0,8}"  # ASCII digits only, no leading zero (Python would reject it)
TRUSTED_ALLOCATION = re.compile(
    rf'(?:(?:untie\({_STEP}\)|(?:assign|forbid)\({_STEP}, "[RH]"\))\n)*', re.ASCII
)
"""An allocation program of the offline meta-planner's form, matched in full: lines
``untie(N)``, ``assign(N, "R")``, ``assign(N, "H")``, ``forbid(N, "R")`` or ``forbid(N,
"H")``, each ending in a newline, nothing else (no spaces, comments or blank lines)."""

_ALLOCATION = frozenset(ALLOCATION_API)
_SELECTION = frozenset(SELECTION_API)
_TRUE = ("1", "true", "yes", "on")
_FALSE = ("", "0", "false", "no", "off")


def is_trusted(source: str, api: Collection[str]) -> bool:
    """Whether ``source`` is one of the offline meta-planner's own programs for ``api``.

    True for the shipped selection strategy (byte for byte, with exactly the selection
    API) and for allocation code every line of which has the fixed form of
    :data:`TRUSTED_ALLOCATION` (with exactly the allocation API); false for anything else.
    """
    if type(source) is not str or isinstance(api, str):
        return False
    try:
        names = frozenset(api)
    except TypeError:  # unhashable names: the sandbox's check says what is wrong
        return False
    if names == _SELECTION:
        return source == offline_strategy()
    if names == _ALLOCATION:
        return TRUSTED_ALLOCATION.fullmatch(source) is not None
    return False


def sandbox_all_requested(environ: Mapping[str, str] | None = None) -> bool:
    """Whether :data:`SANDBOX_ALL_VARIABLE` asks for every program in the sandbox.

    Raises:
        MicobotError: The variable holds something other than a yes or a no.
    """
    value = (os.environ if environ is None else environ).get(SANDBOX_ALL_VARIABLE, "")
    word = value.strip().lower()
    if word in _TRUE:
        return True
    if word in _FALSE:
        return False
    raise MicobotError(
        f"{SANDBOX_ALL_VARIABLE}={value!r} is neither yes nor no: set it to 1 to run every "
        "meta-planner program in the sandbox's worker process, or 0 (the default) to run "
        "the offline meta-planner's own programs in process"
    )


class TrustedRunner:
    """A program runner: the project's own programs in process, the rest in the sandbox.

    Satisfies :class:`~micobot.program.metaplanner.ProgramRunner`. Each program is judged
    by :func:`is_trusted`; a trusted one runs through
    :meth:`Sandbox.run_in_process <micobot.program.sandbox.Sandbox.run_in_process>`, any
    other through :meth:`Sandbox.run <micobot.program.sandbox.Sandbox.run>`. The sandbox's
    worker starts on the first program that needs it, so a robot whose programs are all
    trusted never starts one.

    Args:
        sandbox: The sandbox untrusted programs run in (a new one by default; it may be
            shared with other runners).
        sandbox_all: Send every program to the sandbox's worker (nothing runs in process).

    Attributes:
        in_process: Programs run in this process so far.
        sandboxed: Programs sent to the sandbox so far.
    """

    def __init__(self, sandbox: Sandbox | None = None, *, sandbox_all: bool = False) -> None:
        self.sandbox = sandbox if sandbox is not None else Sandbox()
        self.sandbox_all = sandbox_all
        self.in_process = 0
        self.sandboxed = 0

    def run(self, source: str, inputs: Mapping[str, PlainData], api: Collection[str]) -> list[Call]:
        """Run a program where :func:`is_trusted` says; see :meth:`Sandbox.run
        <micobot.program.sandbox.Sandbox.run>` for the arguments, the result and the errors."""
        if not self.sandbox_all and is_trusted(source, api):
            self.in_process += 1
            return self.sandbox.run_in_process(source, inputs, api)
        self.sandboxed += 1
        return self.sandbox.run(source, inputs, api)

    @property
    def worker_pid(self) -> int | None:
        """The sandbox worker's process id, or ``None`` while none is running."""
        return self.sandbox.worker_pid

    def close(self) -> None:
        """Stop the sandbox's worker, if one is running."""
        self.sandbox.close()

    def __enter__(self) -> TrustedRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def program_runner(sandbox: Sandbox | None = None, *, offline_meta: bool) -> TrustedRunner:
    """The runner a front end gives a robot.

    Args:
        sandbox: The sandbox to send programs to (a new one by default).
        offline_meta: The robot's meta-planner is the offline one. When it is not (a
            language model writes the programs), every program goes to the sandbox.

    Raises:
        MicobotError: :data:`SANDBOX_ALL_VARIABLE` is set to neither a yes nor a no.
    """
    return TrustedRunner(sandbox, sandbox_all=not offline_meta or sandbox_all_requested())
