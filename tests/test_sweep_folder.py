"""A sweep's folder: one writer, one record per key, and no process left behind a kill -9."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from micobot.bench.folder import SweepLock
from micobot.bench.sweep import done_keys, load_records
from micobot.errors import SweepLocked
from tests.clirun import micobot

BENCH = ["-m", "micobot", "bench", "--task", "pour_package", "--methods", "micobot,ask"]
BENCH += ["--moods", "positive", "--p-help", "0.7", "--json"]


def _bench(
    folder: Path, trials: int, *more: str, env: dict[str, str] | None = None
) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, *BENCH, "--trials", str(trials), "--out", str(folder), *more],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=None if env is None else {**os.environ, **env},
    )


def _wait_for(predicate, timeout_s: float = 60.0) -> None:
    end = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError("timed out waiting")
        time.sleep(0.1)


def _children() -> dict[int, int]:
    """Every live process's parent, from /proc."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if fields[0] != "Z":  # a zombie has ended
            parents[int(entry.name)] = int(fields[1])
    return parents


def _descendants(root: int) -> set[int]:
    parents = _children()
    found: set[int] = set()
    frontier = {root}
    while frontier:
        frontier = {pid for pid, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def _alive(pids: set[int]) -> set[int]:
    return pids & set(_children())


def test_a_second_writer_is_refused_while_the_first_runs(tmp_path: Path):
    folder = tmp_path / "b"
    first = _bench(folder, 2000)
    try:
        _wait_for(lambda: (folder / ".lock").is_file() and "pid" in (folder / ".lock").read_text())
        second = micobot(*BENCH[2:], "--trials", "40", "--out", str(folder))
        assert second.returncode == 2
        assert "another sweep is writing this folder" in second.stderr
        assert f"pid {first.pid}" in second.stderr
    finally:
        first.kill()
        first.wait(30)
    # the kernel dropped the killed writer's lock: the folder can be written again
    with SweepLock(folder):
        pass


def test_the_lock_is_exclusive_and_released():
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        with SweepLock(folder), pytest.raises(SweepLocked, match="another sweep"):
            SweepLock(folder).__enter__()
        with SweepLock(folder):
            pass


def test_records_are_one_per_key_the_newest_winning(tmp_path: Path):
    lines = [
        {"key": "a", "summary": {"success": False}},
        {"key": "b", "summary": {"success": True}},
        {"key": "a", "summary": {"success": True}},
        {"key": "c", "summary": {"success": True, "llm_fallbacks": {"meta": 1}}},
    ]
    (tmp_path / "episodes.jsonl").write_text(
        "".join(json.dumps(r) + "\n" for r in lines) + "not json\n[1]\n"
    )
    records = load_records(tmp_path)
    assert [r["key"] for r in records] == ["a", "b", "c"]
    assert records[0]["summary"]["success"] is True
    assert done_keys(tmp_path) == {"a", "b"}  # a fallen-back episode is not done


def test_a_sweep_of_offline_programs_starts_no_sandbox_worker(tmp_path: Path):
    folder = tmp_path / "b"
    # 400 episodes: the pool is still playing when its processes are counted (80 of them,
    # about 0.2 s of two workers, could be over by the time the 20th record was seen)
    sweep = _bench(folder, 200, "--workers", "2", env={"MICOBOT_SANDBOX_ALL": "0"})
    try:
        _wait_for(lambda: len(load_records(folder)) >= 20)  # MICoBot's episodes well under way
        family = _descendants(sweep.pid)
        done = len(load_records(folder))
    finally:
        os.kill(sweep.pid, signal.SIGKILL)
        sweep.wait(30)
    assert done < 400  # counted while the pool played
    # the two pool workers and the reporting process, and no sandbox worker under any
    assert len(family) == 3, family


def test_kill_9_of_a_sweep_with_workers_leaves_no_process(tmp_path: Path):
    folder = tmp_path / "b"
    # Every program in the sandbox, so that each pool worker has a sandbox worker to leave
    # behind (by default the offline programs run in process and start none).
    sweep = _bench(folder, 200, "--workers", "2", env={"MICOBOT_SANDBOX_ALL": "1"})
    try:
        # the pool workers and their sandbox workers are up once episodes come in
        _wait_for(
            lambda: (folder / "episodes.jsonl").is_file() and len(_descendants(sweep.pid)) >= 4
        )
        family = _descendants(sweep.pid)
    finally:
        os.kill(sweep.pid, signal.SIGKILL)
        sweep.wait(30)
    _wait_for(lambda: not _alive(family), timeout_s=10.0)
    print(f"kill -9: {len(family)} child processes before, {len(_alive(family))} after")
    assert not _alive(family)
