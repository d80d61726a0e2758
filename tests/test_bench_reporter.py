"""The report made while a sweep runs, and the one pool that plays RECB after MICoBot's
episodes of the same task: the same records, summaries and plots as a sweep in two passes
summarised from its log."""

from __future__ import annotations

import gc
import json
import random
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from micobot import bench
from micobot.bench.reporter import Reporter


def _jobs(trials: int = 2) -> list[bench.Job]:
    return bench.plan_sweep(
        ["pour_package", "assemble_car"],
        ["micobot", "recb", "random"],
        ["negative"],
        [0.3, 1.0],
        trials,
        people=["calibrated", "stubborn"],
    )


@pytest.fixture(scope="module")
def played(
    tmp_path_factory: pytest.TempPathFactory,
) -> tuple[list[bench.Job], list[dict[str, Any]]]:
    """One sweep's jobs and records (two families, two tasks, RECB), played once."""
    folder = tmp_path_factory.mktemp("played")
    jobs = _jobs()
    bench.run_sweep(jobs, folder)
    return jobs, bench.load_records(folder)


def test_one_pool_gives_recb_the_share_the_two_pass_sweep_gave(tmp_path: Path, played):
    """Two workers, RECB played as soon as MICoBot's episodes of its task are in, give the
    records one process gives in two passes; so does a sweep resumed with part of MICoBot's
    episodes (and records of other trials) already in the folder."""
    jobs, one = played
    bench.run_sweep(jobs, tmp_path / "two", workers=2)
    assert sorted(map(json.dumps, bench.load_records(tmp_path / "two"))) == sorted(
        map(json.dumps, one)
    )
    more = _jobs(trials=3)  # a third trial: MICoBot's share of every task moves
    resumed = tmp_path / "resumed"
    bench.run_sweep([j for j in more if j.method == "micobot"][::2], resumed, workers=2)
    bench.run_sweep(more[: len(more) // 3], resumed, workers=2)
    bench.run_sweep(more, resumed, workers=2)
    bench.run_sweep(more, tmp_path / "once")
    mine = {r["key"]: r for r in bench.load_records(resumed)}
    assert mine == {r["key"]: r for r in bench.load_records(tmp_path / "once")}
    recb = [r for r in mine.values() if r["method"] == "recb"]
    assert recb
    assert 0.5 not in {r["p_c"] for r in recb}  # every share measured


def test_the_pool_plays_batches_of_several_episodes_with_the_same_records(
    tmp_path: Path, played, monkeypatch: pytest.MonkeyPatch
):
    """Batches of up to eight consecutive jobs a pool task (RECB's released in the middle
    of a batch of MICoBot's), whole or resumed in parts, give the records one process
    gives."""
    from micobot.bench import sweep

    jobs, one = played
    monkeypatch.setattr(sweep, "POOL_BATCHES_PER_WORKER", 1)
    assert sweep.pool_batch(len(jobs), 2) == sweep.POOL_MAX_BATCH > 1
    bench.run_sweep(jobs, tmp_path / "batched", workers=2)
    assert gc.get_freeze_count() == 0  # frozen only while the pool forked
    assert sorted(map(json.dumps, bench.load_records(tmp_path / "batched"))) == sorted(
        map(json.dumps, one)
    )
    for workers in (2, 1):  # resumed: RECB's first jobs take the share of what is in
        bench.run_sweep(jobs[5:17], tmp_path / f"resumed{workers}", workers=workers)
        bench.run_sweep(jobs, tmp_path / f"resumed{workers}", workers=workers)
    two, one = (bench.load_records(tmp_path / f"resumed{w}") for w in (2, 1))
    assert {r["key"]: r for r in two} == {r["key"]: r for r in one}


def test_a_pool_batch_is_at_least_one_episode_and_at_most_the_cap():
    from micobot.bench.sweep import POOL_BATCHES_PER_WORKER, POOL_MAX_BATCH, pool_batch

    assert pool_batch(0, 2) == pool_batch(1, 2) == pool_batch(5, 0) == 1
    assert pool_batch(2880, 2) == POOL_MAX_BATCH
    assert pool_batch(3 * 2 * POOL_BATCHES_PER_WORKER, 2) == 3  # a small sweep: finer


def test_the_sweep_warms_up_on_the_first_offline_job_of_each_task_and_method():
    from micobot.bench.sweep import _warm_ups

    jobs = [*_jobs(), *bench.plan_sweep(["pour_package"], ["llm"], ["positive"], [1.0], 1)]
    warm = _warm_ups(jobs)
    assert [(j.task, j.method) for j in warm] == [
        ("pour_package", "micobot"),
        ("pour_package", "recb"),
        ("pour_package", "random"),
        ("assemble_car", "micobot"),
        ("assemble_car", "recb"),
        ("assemble_car", "random"),
    ]
    assert all(j is next(k for k in jobs if (k.task, k.method) == (j.task, j.method)) for j in warm)


def test_warm_ups_in_a_sandbox_worker_leave_the_pool_its_own(
    tmp_path: Path, played, monkeypatch: pytest.MonkeyPatch
):
    """Every program in the sandbox's worker (MICOBOT_SANDBOX_ALL=1): the worker the sweep's
    own warm-ups started is stopped before the pool forks, and the records are the same."""
    from micobot.bench import sweep

    jobs, one = played
    monkeypatch.setenv("MICOBOT_SANDBOX_ALL", "1")
    for made in (sweep._runner, sweep._sandbox):
        made.cache_clear()
    try:
        bench.run_sweep(jobs, tmp_path / "all", workers=2)
        assert sweep._runner(True).sandboxed > 0  # the warm-ups' programs went there
        assert sweep._sandbox().worker_pid is None
    finally:
        sweep._sandbox().close()
        for made in (sweep._runner, sweep._sandbox):
            made.cache_clear()
    assert sorted(map(json.dumps, bench.load_records(tmp_path / "all"))) == sorted(
        map(json.dumps, one)
    )


def _log(folder: Path, lines: list[dict[str, Any]]) -> list[dict[str, Any]]:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / bench.EPISODES).write_text("".join(json.dumps(r) + "\n" for r in lines))
    return bench.load_records(folder)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), known=st.floats(0.0, 1.0), background=st.booleans())
def test_the_report_is_the_summary_of_the_folders_records(
    tmp_path_factory: pytest.TempPathFactory, played, seed: int, known: float, background: bool
):
    """Whichever records were in the folder before, in whatever order the rest arrive,
    with records of other jobs and fallen-back ones played again, the report made as they
    come in is the summary of the log's records of the jobs, and its plots are the plots of
    that summary (byte for byte)."""
    jobs, records = played
    rnd = random.Random(seed)
    shuffled = list(records)
    rnd.shuffle(shuffled)
    cut = int(known * len(shuffled))
    before, after = shuffled[:cut], shuffled[cut:]
    other = {**records[0], "key": "another trial's key"}
    fallen = [
        {**r, "summary": {**r["summary"], "llm_fallbacks": {"nlu": 1}}}
        for r in rnd.sample(after, min(3, len(after)))
    ]
    folder = tmp_path_factory.mktemp("report")
    start = _log(folder / "log", [*before, other, *fallen])
    reporter = Reporter(jobs, folder, background=background)
    with reporter:
        reporter.start(start)
        for record in after:
            reporter.add(record)
        report = reporter.finish()
    log = _log(folder / "log", [*before, other, *fallen, *after])
    wanted = {j.key for j in jobs}
    ours = [r for r in log if r["key"] in wanted]
    assert report.records == ours
    assert report.families == bench.summarise_families(ours)
    assert json.dumps(report.families) == json.dumps(bench.summarise_families(ours))
    if report.plotted:
        for family, summary in report.families.items():
            bench.plot_success_vs_effort(summary, folder / "effort.png")
            bench.plot_p_help([r for r in ours if r["people"] == family], folder / "p.png")
            assert (folder / f"success_vs_effort-{family}.png").read_bytes() == (
                folder / "effort.png"
            ).read_bytes()
            assert (folder / f"p_help-{family}.png").read_bytes() == (folder / "p.png").read_bytes()


@pytest.mark.parametrize("background", [False, True])
def test_a_plot_that_fails_leaves_the_summary_to_be_written_first(
    tmp_path: Path, played, monkeypatch: pytest.MonkeyPatch, background: bool
):
    """As the report made after the sweep did: the tables are written, then the error."""
    import micobot.bench.reporter as reporting

    def broken(*args: object) -> None:
        raise RuntimeError("the plot broke")

    monkeypatch.setattr(reporting, "plot_p_help", broken)  # a forked reporter has it too
    jobs, records = played
    with Reporter(jobs, tmp_path, background=background) as reporter:
        reporter.start(records)
        report = reporter.finish()
    assert report.families == bench.summarise_families(records)
    assert isinstance(report.failed, RuntimeError)
    assert not report.plotted


def test_the_p_help_plot_is_drawn_once_micobots_records_are_in_and_again_if_one_changes(
    tmp_path: Path, played
):
    """It needs only MICoBot's records: drawn as soon as the last of a family's is in, before
    the rest of the sweep, the same PNG as drawn from the whole log; a MICoBot record that
    comes in again after (another value) has it drawn again at the end."""
    pytest.importorskip("matplotlib")
    jobs, records = played
    family = "calibrated"
    ours = [r for r in records if r["people"] == family]
    first = sorted(ours, key=lambda r: r["method"] != "micobot")  # MICoBot's first
    path = tmp_path / f"p_help-{family}.png"
    with Reporter([j for j in jobs if j.people == family], tmp_path, background=False) as r:
        r.start([])
        for record in first:
            r.add(record)
            if record["method"] != "micobot":
                break
        assert path.is_file()  # before the other methods' records are all in
        drawn = path.read_bytes()
        longest = max(
            (x for x in ours if x["method"] == "micobot" and 0 < x["p_help"] < 1),
            key=lambda x: len(x["p_help_estimates"]),
        )
        changed = {**longest, "p_help_estimates": [*longest["p_help_estimates"], 0.0, 1.0]}
        for record in first:
            r.add(changed if record["key"] == longest["key"] else record)
        report = r.finish()
    assert report.plotted
    bench.plot_p_help(first, tmp_path / "early.png")
    assert (tmp_path / "early.png").read_bytes() == drawn
    final = [changed if x["key"] == longest["key"] else x for x in first]
    bench.plot_p_help(final, tmp_path / "late.png")
    assert path.read_bytes() == (tmp_path / "late.png").read_bytes() != drawn


def test_a_pool_worker_collects_with_the_pools_thresholds():
    """What the warm-ups made is frozen and episodes make few cycles: a worker collects at
    POOL_GC_THRESHOLD, not at Python's default (and this process keeps its own)."""
    import os
    from concurrent.futures import ProcessPoolExecutor

    from micobot.bench import sweep

    mine = gc.get_threshold()
    with ProcessPoolExecutor(1, initializer=sweep._pool_worker, initargs=(os.getpid(),)) as pool:
        assert pool.submit(gc.get_threshold).result() == sweep.POOL_GC_THRESHOLD != mine
    assert gc.get_threshold() == mine


def test_an_error_while_the_sweep_is_prepared_ends_the_early_reporting_process():
    """`micobot bench` forks its reporting process before it loads the tasks: when that
    fails (an unknown task, say), the process is ended, not waited for while it imports
    scipy and matplotlib; without an error it is shut down as usual."""
    import signal

    from micobot.bench.reporter import early_reporting

    workers: list[Any] = []

    def prepare() -> None:
        with early_reporting(tests=True) as pool:
            assert pool.submit(sum, [1, 2]).result() == 3  # it runs
            # the executor's worker processes, where early_reporting finds them
            workers.extend(pool._processes.values())
            raise RuntimeError("no such task")

    noted: list[int] = []
    before = signal.signal(signal.SIGTERM, lambda number, frame: noted.append(number))
    try:
        with pytest.raises(RuntimeError, match="no such task"):
            prepare()
    finally:
        signal.signal(signal.SIGTERM, before)
    assert not noted  # the signal went to the worker, not here
    # ended by SIGTERM, not shut down as usual, even with a handler installed here that only
    # notes the signal (a web server's): the worker dies of it all the same
    assert len(workers) == 1
    assert workers[0].exitcode == -signal.SIGTERM
    with early_reporting(tests=False) as pool:
        workers = list(pool._processes.values())
    assert [w.exitcode for w in workers] == [0]  # shut down as usual
