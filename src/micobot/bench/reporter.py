"""The report made while the sweep runs: each task's summary, each family's plots, as soon
as their episodes are in, in a process of their own.

``micobot bench`` spent about a tenth of the whole table's time after the last episode,
on one core, with the other idle: importing scipy and matplotlib, each method's tests
against MICoBot, the effort plot's label placement (issue 19). A :class:`Reporter` is handed
the folder's records as the sweep reads them and every new record as it is written; once
every episode of a (family, task) is in, that task's summary (:func:`summarise`) is made in
the reporting process while the sweep plays the rest, and once a family's summaries are
back, its two plots. What it makes is what the summary of the whole folder makes: the
summary of a family is the summaries of its tasks, each made from the same records
(:func:`summarise` groups by task and sorts by key), and each plot is drawn from the same
summary or the same records in the same order (the log's, as :func:`load_records` keeps
it).

The reporting process is forked before the sweep's pool and imports scipy and matplotlib
at once, so that their import overlaps the first episodes instead of following the last.
A front end can fork it earlier still (:func:`reporting_process`), before it loads the
tasks and plans the sweep, so that the import overlaps that work too, on a core that would
otherwise be idle. The p_H plot needs only MICoBot's records: it is drawn as soon as the
last of a family's is in, while the sweep plays the rest, so that only the effort plot
follows the last episode.
"""

from __future__ import annotations

import os
import signal
from collections import defaultdict
from collections.abc import Iterable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from micobot.bench.metrics import record_label, summarise
from micobot.bench.report import plot_p_help, plot_success_vs_effort
from micobot.llm.client import fell_back
from micobot.processes import die_with_parent

if TYPE_CHECKING:
    from micobot.bench.sweep import Job

Summary = dict[str, dict[str, dict[str, Any]]]
"""One family's summary: per task, per method, the figures (:func:`summarise`)."""


@dataclass
class Report:
    """What the sweep's records come to.

    Attributes:
        records: The records of the jobs, in the log's order (as :func:`load_records` and
            a filter by key give them).
        families: Per family, its summary (:func:`summarise_families`).
        plotted: Whether the plots were drawn (``False`` without matplotlib).
        failed: What a plot raised, if one did: for the caller to raise once it has
            written the tables (as a report made after the sweep would have them).
    """

    records: list[dict[str, Any]]
    families: dict[str, Summary]
    plotted: bool = True
    failed: BaseException | None = None


@dataclass
class _Group:
    family: str
    label: str
    wanted: set[str]
    missing: set[str]
    summary: Future[Summary] | None = None


@dataclass
class _Family:
    name: str
    groups: list[_Group] = field(default_factory=list)
    plots: list[Future[bool]] = field(default_factory=list)
    plotting: bool = False
    micobot: set[str] = field(default_factory=set)  # MICoBot's keys not yet in
    p_help: Future[bool] | None = None  # its p_H plot, once asked for
    p_help_stale: bool = False  # a MICoBot record came in after it was asked for


def _prepare(tests: bool) -> None:
    """Import what the report needs while the sweep starts (a warm-up task): matplotlib,
    and scipy's tests when methods are compared with MICoBot."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot
    except ImportError:
        pass
    if tests:
        from scipy import stats  # noqa: F401


def reporting_process(*, tests: bool) -> ProcessPoolExecutor:
    """The process a :class:`Reporter` makes its summaries and plots in, forked now and
    importing matplotlib (and scipy's tests when ``tests``, methods compared with MICoBot)
    at once. Fork it before any thread starts; hand it to the reporter (``process=``),
    which shuts it down, or shut it down yourself."""
    pool = ProcessPoolExecutor(1, initializer=_reporting_worker, initargs=(os.getpid(),))
    pool.submit(_prepare, tests)  # starts it now, before any thread of the sweep
    return pool


def _reporting_worker(parent: int) -> None:
    """The reporting process's start: it dies of SIGTERM (:func:`early_reporting` ends it
    so), whatever handler the process it was forked from had installed (a web server's, say,
    which only asks its loop to stop: the worker then ran on and exited 0), and with its
    parent."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    die_with_parent(parent)


@contextmanager
def early_reporting(*, tests: bool) -> Iterator[ProcessPoolExecutor]:
    """:func:`reporting_process`, for a front end to fork before it prepares the sweep and
    hand to its :class:`Reporter`. When the preparation fails, the process is ended at once
    rather than waited for: its imports take about a second, and an error (an unknown task,
    say) is not to wait for them."""
    pool = reporting_process(tests=tests)
    try:
        yield pool
    except BaseException:
        # the executor has no public way to end a busy worker (until Python 3.14's
        # terminate_workers); its worker processes are in _processes
        for process in list((getattr(pool, "_processes", None) or {}).values()):
            process.terminate()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _plot_effort(summary: Summary, folder: Path, name: str) -> bool:
    try:
        plot_success_vs_effort(summary, folder / f"success_vs_effort-{name}.png")
    except ImportError:
        return False
    return True


def _plot_p_help(records: Sequence[dict[str, Any]], folder: Path, name: str) -> bool:
    try:
        plot_p_help(records, folder / f"p_help-{name}.png")
    except ImportError:
        return False
    return True


class Reporter:
    """The summaries and plots of a sweep's jobs, made as their episodes come in.

    Args:
        jobs: The sweep's jobs (what the report is of).
        folder: Where the plots go (``success_vs_effort-NAME.png``, ``p_help-NAME.png``).
        plots: Whether to draw the plots.
        background: Make the summaries and plots in a process of their own (``False``:
            here, as their records come in and in :meth:`finish`).
        process: That process, forked already (:func:`reporting_process`); the reporter
            shuts it down. By default it forks its own.

    Use it as a context manager, before the sweep's pool starts; hand :meth:`start` the
    folder's records (``run_sweep``'s ``on_start``) and :meth:`add` each new one
    (``on_done``); :meth:`finish` waits for what is left.
    """

    def __init__(
        self,
        jobs: Iterable[Job],
        folder: Path,
        *,
        plots: bool = True,
        background: bool = True,
        process: ProcessPoolExecutor | None = None,
    ) -> None:
        jobs = list(jobs)
        self.folder, self.plots = folder, plots
        self._records: dict[str, dict[str, Any]] = {}
        self._wanted: set[str] = set()
        self._families: dict[str, _Family] = {}
        self._groups: dict[str, _Group] = {}  # by key
        by_group: dict[tuple[str, str], set[str]] = defaultdict(set)
        micobot: dict[str, set[str]] = defaultdict(set)
        for job in jobs:
            key = job.key
            by_group[(job.people, record_label(vars(job)))].add(key)  # asdict's fields
            self._wanted.add(key)
            if job.method == "micobot":
                micobot[job.people].add(key)
        for (family, label), keys in sorted(by_group.items()):
            group = _Group(family, label, keys, set(keys))
            self._families.setdefault(family, _Family(family)).groups.append(group)
            for key in keys:
                self._groups[key] = group
        for family, keys in micobot.items():
            self._families[family].micobot = set(keys)
        self._pool: ProcessPoolExecutor | None = process
        if process is None and background:
            methods = {(job.people, job.task, job.method) for job in jobs}
            tests = any(m != "micobot" and (f, t, "micobot") in methods for f, t, m in methods)
            self._pool = reporting_process(tests=tests)

    def __enter__(self) -> Reporter:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)

    def start(self, records: Sequence[dict[str, Any]]) -> None:
        """The folder's records before the sweep plays anything (:func:`load_records`)."""
        for record in records:
            key = str(record["key"])
            self._records[key] = record
            group = self._groups.get(key)
            if group is not None and not fell_back(record.get("summary", {})):
                group.missing.discard(key)  # done: the sweep does not play it again
                self._families[group.family].micobot.discard(key)
        self._advance()

    def add(self, record: dict[str, Any]) -> None:
        """A record the sweep has just written."""
        key = str(record["key"])
        self._records[key] = record
        group = self._groups.get(key)
        p_help_due = False
        if group is not None:
            group.missing.discard(key)
            if record["method"] == "micobot":
                family = self._families[group.family]
                family.micobot.discard(key)
                family.p_help_stale = family.p_help is not None  # drawn without this one
                p_help_due = not family.micobot
        if (group is not None and not group.missing) or p_help_due or self._plots_due():
            self._advance()

    def finish(self) -> Report:
        """Wait for every summary and plot; the report of the jobs' records."""
        self._advance(final=True)
        families = {name: self._summary(family) for name, family in sorted(self._families.items())}
        families = {name: summary for name, summary in families.items() if summary}
        plotted, failed = True, None
        for future in (f for family in self._families.values() for f in family.plots):
            failed = failed or future.exception()
            plotted = plotted and failed is None and bool(future.result())
        return Report(self._ours(), families, plotted, failed)

    def _p_help_records(self, family: _Family) -> list[dict[str, Any]]:
        """The family's records the p_H plot is drawn from, in the log's order: it draws the
        first of the longest; only MICoBot's with estimates are candidates."""
        records = [
            r
            for g in family.groups
            for r in self._ours(g)
            if r["method"] == "micobot" and r.get("p_help_estimates")
        ]
        order = {k: i for i, k in enumerate(self._records)}
        records.sort(key=lambda r: order[str(r["key"])])
        return records

    def _plot_p_help(self, family: _Family) -> None:
        """Ask for the family's p_H plot, from its records as they are now."""
        name = Path(family.name).stem  # a family given as a profile file: its name
        records = self._p_help_records(family)
        family.p_help = self._submit(_plot_p_help, records, self.folder, name)
        family.p_help_stale = False
        family.plots.append(family.p_help)

    def _ours(self, group: _Group | None = None) -> list[dict[str, Any]]:
        wanted = self._wanted if group is None else group.wanted
        return [r for k, r in self._records.items() if k in wanted]

    def _plots_due(self) -> bool:
        """Whether a family's summaries are all back and its plots not yet asked for."""
        return self.plots and any(
            not f.plotting and all(g.summary is not None and g.summary.done() for g in f.groups)
            for f in self._families.values()
        )

    def _advance(self, final: bool = False) -> None:
        for family in self._families.values():
            for group in family.groups:
                if group.summary is None and (not group.missing or final):
                    group.summary = self._submit(summarise, self._ours(group))
            if not self.plots:
                continue
            # every MICoBot record is in: the p_H plot can be drawn while the sweep plays the
            # rest (a family without such records waits for its summary: it draws nothing)
            if (
                family.p_help is None
                and not family.micobot
                and not final
                and self._p_help_records(family)
            ):
                self._plot_p_help(family)
            if family.plotting:
                if final and family.p_help_stale:  # drawn before a record changed
                    self._plot_p_help(family)
                continue
            summaries = [g.summary for g in family.groups]
            if all(s is not None and (s.done() or final) for s in summaries):
                family.plotting = True
                summary = self._summary(family)
                if not summary:  # no records: summarise_families has no such family
                    continue
                name = Path(family.name).stem  # a family given as a profile file: its name
                family.plots.append(self._submit(_plot_effort, summary, self.folder, name))
                if family.p_help is None or family.p_help_stale:
                    self._plot_p_help(family)

    def _summary(self, family: _Family) -> Summary:
        """The family's summary: its tasks' (``groups`` are sorted by task, as
        :func:`summarise` sorts them)."""
        out: Summary = {}
        for group in family.groups:
            assert group.summary is not None
            out.update(group.summary.result())
        return out

    def _submit(self, fn: Any, *args: Any) -> Future[Any]:
        if self._pool is not None:
            return self._pool.submit(fn, *args)
        done: Future[Any] = Future()  # here and now, failing as the process's would
        try:
            done.set_result(fn(*args))
        except Exception as exc:
            done.set_exception(exc)
        return done


__all__ = ["Report", "Reporter", "early_reporting", "reporting_process"]
