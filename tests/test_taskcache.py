"""What a process reuses between episodes: the same values as made anew, never another
episode's experience, files read once until they change."""

from __future__ import annotations

import contextlib
import copy
import json
import os
import pickle
import threading
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import micobot.allocation as allocation
import micobot.modelfiles as modelfiles
from micobot.agent import Agent
from micobot.allocation import Allocator
from micobot.bench.sweep import plan_sweep, run_job
from micobot.constraints import Assign, AtMost, Constraint, Forbid
from micobot.engines import offline_parser
from micobot.errors import MicobotError
from micobot.qfunctions import ExperiencedRobotQ, HumanQ, PriorRobotQ, cache_key
from micobot.robotq import LearnedRobotQ, load, robot_q, shipped_model_folder
from micobot.skills import DEFAULT_SKILLS
from micobot.taskcache import BoundedCache
from micobot.taskfile import load_task
from micobot.world import World


def test_a_bounded_cache_keeps_the_most_recently_used_and_makes_each_value_once():
    cache: BoundedCache[int] = BoundedCache(2)
    made: list[str] = []

    def make(key: str) -> int:
        made.append(key)
        return len(made)

    assert cache.get("a", lambda: make("a")) == 1
    assert cache.get("b", lambda: make("b")) == 2
    assert cache.get("a", lambda: make("a")) == 1  # a is now the most recent
    cache.get("c", lambda: make("c"))  # so b goes
    assert len(cache) == 2
    assert cache.get("a", lambda: make("a")) == 1
    assert cache.get("b", lambda: make("b")) == 4
    assert made == ["a", "b", "c", "b"]
    with pytest.raises(ValueError, match="at least one"):
        BoundedCache(0)


def test_threads_asking_at_once_all_get_the_one_value_kept():
    cache: BoundedCache[object] = BoundedCache(4)
    got: list[object] = []
    barrier = threading.Barrier(8)

    def ask() -> None:
        barrier.wait()
        got.append(cache.get("k", object))

    threads = [threading.Thread(target=ask) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len({id(v) for v in got}) == 1


def _allocator(task: str, *, attempts: tuple[tuple[int, bool], ...] = ()) -> Allocator:
    """A new episode's allocator: fresh world and Q-functions, as every build makes them."""
    world = World(load_task(task))
    experience = ExperiencedRobotQ(robot_q(world), world.task.timeout_s)
    for step, succeeded in attempts:
        experience.observe(world.task.steps[step], succeeded)
    return Allocator(world, experience, HumanQ(world))


def test_a_new_episodes_allocator_reuses_the_tables_another_made():
    first, second = _allocator("pack_gift_box"), _allocator("pack_gift_box")
    state = first.world.initial_state()
    assert first._tables(state, 0) is second._tables(state, 0)


@settings(max_examples=25, deadline=None)
@given(
    seen=st.lists(st.tuples(st.integers(0, 7), st.booleans()), max_size=4),
    first=st.integers(0, 7),
)
def test_shared_tables_are_those_made_anew_and_never_another_episodes(
    seen: list[tuple[int, bool]], first: int
):
    # One episode saw some attempts (its tables go into the process's cache); a fresh
    # episode with none, and one that saw the same, must get what an allocator that shares
    # nothing makes.
    world = World(load_task("assemble_car"))
    state = world.initial_state()
    for step in world.task.steps[:first]:
        state = world.apply(state, step.primitive, Agent.ROBOT, step=step)
    _allocator("assemble_car", attempts=tuple(seen)).allocate(
        state, alpha=1.0, p_help=0.5, first=first
    )
    for attempts in ((), tuple(seen)):
        shared = _allocator("assemble_car", attempts=attempts)
        alone = _allocator("assemble_car", attempts=attempts)
        alone._world_key = None  # as for a world whose content is not hashed
        made = zip(shared._tables(state, first), alone._tables(state, first), strict=True)
        for got, want in made:
            if isinstance(got, np.ndarray) and isinstance(want, np.ndarray):
                assert np.array_equal(got, want)
                assert not got.flags.writeable
            else:
                assert got == want


_CONSTRAINT = st.one_of(
    st.builds(Assign, st.integers(0, 7), st.sampled_from(Agent), st.integers(0, 9)),
    st.builds(Forbid, st.integers(0, 7), st.sampled_from(Agent), st.integers(0, 9)),
    st.builds(
        AtMost,
        st.sampled_from(Agent),
        st.integers(0, 4),
        st.none() | st.frozensets(st.integers(0, 7), min_size=1),
        st.integers(0, 9),
    ),
)


@settings(max_examples=40, deadline=None)
@given(
    seen=st.lists(st.tuples(st.integers(0, 7), st.booleans()), max_size=3),
    first=st.integers(0, 7),
    constraints=st.lists(_CONSTRAINT, max_size=5),
    p_help=st.sampled_from([0.05, 0.3, 0.5, 1.0]),
    alpha=st.sampled_from([0.5, 1.0, 10.0]),
    where=st.integers(0, 100),
)
def test_a_shared_plan_is_the_plan_made_anew_and_never_another_episodes(
    seen: list[tuple[int, bool]],
    first: int,
    constraints: list[Constraint],
    p_help: float,
    alpha: float,
    where: int,
):
    """A call like one before (in any episode of the process) gets the plan an allocator
    that shares nothing makes, or the same error; another episode's experience, other
    constraints or another place never hand it theirs."""
    world = World(load_task("assemble_car"))
    state = world.initial_state()
    for step in world.task.steps[:first]:
        state = world.apply(state, step.primitive, Agent.ROBOT, step=step)
    site = world.sites[where % len(world.sites)]
    state = state.with_agent(Agent.ROBOT, site)

    def plan(allocator: Allocator) -> object:
        try:
            return allocator.allocate(
                state, alpha=alpha, p_help=p_help, constraints=constraints, first=first
            )
        except MicobotError as exc:
            return type(exc), str(exc)

    plan(_allocator("assemble_car", attempts=tuple(seen)))  # another episode's, shared
    with contextlib.suppress(MicobotError):  # another call: other constraints, p_H, state
        _allocator("assemble_car").allocate(
            world.initial_state(), alpha=alpha, p_help=1.0, constraints=constraints[:-1]
        )
    for attempts in ((), tuple(seen)):
        alone = _allocator("assemble_car", attempts=attempts)
        alone._world_key = None  # as for a world whose content is not hashed: nothing shared
        want = plan(alone)
        assert plan(_allocator("assemble_car", attempts=attempts)) == want
        assert plan(_allocator("assemble_car", attempts=attempts)) == want  # now shared


def test_after_an_attempt_only_the_tried_steps_row_is_made_again(monkeypatch):
    for cache in (allocation._SHARED, allocation._ROWS, allocation._ROLLOUTS):
        cache.clear()
    made: list[int] = []
    real = Allocator._make_row

    def counted(self, state, step):
        made.append(step.index)
        return real(self, state, step)

    monkeypatch.setattr(Allocator, "_make_row", counted)
    episode = _allocator("serve_dinner")
    state = episode.world.initial_state()
    before = episode._tables(state, 0)
    assert made == list(range(len(episode.world.task.steps)))
    experience = episode.q_robot
    assert isinstance(experience, ExperiencedRobotQ)
    experience.observe(episode.world.task.steps[3], False)
    made.clear()
    after = episode._tables(state, 0)
    assert made == [3]  # the other rows, and the rollout, are the ones made before
    assert not np.array_equal(after[0][3], before[0][3])  # a failure costs the robot more
    assert np.array_equal(np.delete(after[0], 3, 0), np.delete(before[0], 3, 0))
    assert np.array_equal(after[1], before[1])
    made.clear()
    other = _allocator("serve_dinner", attempts=((3, False),))  # another episode, same attempts
    assert all(
        np.array_equal(a, b) for a, b in zip(other._tables(state, 0)[:3], after[:3], strict=True)
    )
    assert made == []


def test_the_experience_and_the_model_are_part_of_the_key():
    world = World(load_task("assemble_car"))
    base = robot_q(world)
    assert isinstance(base, LearnedRobotQ)
    fresh, seen = (ExperiencedRobotQ(base, world.task.timeout_s) for _ in range(2))
    again = ExperiencedRobotQ(robot_q(World(load_task("assemble_car"))), world.task.timeout_s)
    assert cache_key(fresh) == cache_key(again)  # another episode's objects, the same content
    before = cache_key(seen)
    seen.observe(world.task.steps[2], False)
    assert cache_key(seen) != before
    seen.reset()
    assert cache_key(seen) == before
    assert cache_key(PriorRobotQ(world)) != cache_key(base)
    assert cache_key(PriorRobotQ(world)) != cache_key(PriorRobotQ(world, min_success=0.2))
    other = World(world.task, DEFAULT_SKILLS.with_skill(next(iter(DEFAULT_SKILLS.values()))))
    assert cache_key(HumanQ(other)) is None  # a skill library of its own: not shared

    class Slower(HumanQ):  # a subclass that changes the values never shares its base's
        pass

    assert cache_key(Slower(world)) != cache_key(HumanQ(world))


def test_an_alpha_variant_of_a_task_does_not_share_the_originals_tables():
    task = load_task("pour_package")
    variant = task.model_copy(update={"alpha": task.alpha * 2})
    assert cache_key(HumanQ(World(task))) != cache_key(HumanQ(World(variant)))


def test_the_shared_parser_keeps_nothing_between_calls():
    task = load_task("pack_gift_box")
    parser = offline_parser(task)
    assert offline_parser(load_task("pack_gift_box")) is parser  # per task content

    def state() -> bytes:  # what a reading may depend on: all but the pure look-up memos
        return pickle.dumps({k: v for k, v in vars(parser).items() if not k.startswith("_memo")})

    before = state()
    lines = ("I'll fold the box, you get the ribon", "no", "that one", "", "x" * 3000)
    first = [parser.parse(text, pending=(1, 2), next_step=1) for text in lines]
    assert state() == before
    for name, memo in vars(parser).items():
        if name.startswith("_memo"):
            memo.clear()  # the memos only save work: emptied, every reading is the same
    assert [parser.parse(text, pending=(1, 2), next_step=1) for text in lines] == first


def test_a_model_file_is_read_once_until_it_changes(tmp_path: Path, monkeypatch):
    task = load_task("pour_package")
    folder = shipped_model_folder(task)
    assert folder is not None
    for name in ("qr.npz", "qr.json"):
        (tmp_path / name).write_bytes((folder / name).read_bytes())
    reads: list[Path] = []
    real = modelfiles._read_npz

    def counted(path: Path) -> dict[str, np.ndarray]:
        reads.append(path)
        return real(path)

    monkeypatch.setattr(modelfiles, "_read_npz", counted)
    first, second = load(tmp_path, task), load(tmp_path, task)
    assert len(reads) == 1
    assert first.digest == second.digest
    assert first is second  # read and checked once: shared, so nobody may change it
    with pytest.raises(TypeError, match="cannot be changed"):
        first.schema["task"] = "tampered"
    with pytest.raises(TypeError, match="cannot be changed"):
        first.schema.update(task="tampered")
    with pytest.raises(ValueError, match="read-only"):
        first.b1[0] = 0.0
    assert load(tmp_path, task).schema["task"] == task.name
    assert copy.deepcopy(first.schema) == first.schema  # copies and pickles still work
    with np.load(tmp_path / "qr.npz") as data:
        arrays = {k: data[k] for k in data.files}
    arrays["b1"] = arrays["b1"] + 1.0
    np.savez(tmp_path / "qr.npz", **arrays)
    os.utime(tmp_path / "qr.npz", ns=(1, 1))  # another mtime whatever the clock's grain
    third = load(tmp_path, task)
    assert len(reads) == 2
    assert third.digest != first.digest
    assert third.b1[0] == pytest.approx(first.b1[0] + 1.0)
    assert json.loads((tmp_path / "qr.json").read_text())["task"] == task.name


def test_episodes_after_others_in_one_process_are_those_played_alone():
    jobs = plan_sweep(["pack_gift_box"], ["micobot", "fixed-qr", "ask", "rl"], trials=1)
    jobs = [j for j in jobs if j.p_help in (0.3, 1.0)]
    together = [run_job(j) for j in jobs]
    for job, record in zip(jobs, together, strict=True):
        _fresh_process()
        assert run_job(job) == record, job.key


def _fresh_process() -> None:
    """Empty every cache issue 19 added, as in a process that has played nothing."""
    from micobot import engines, rl, robotq, taskcache
    from micobot.dialog import phrasing
    from micobot.people import hearing
    from micobot.sim import humans, layout, rlenv

    for cache in (
        allocation._SHARED,
        allocation._ROWS,
        allocation._ROLLOUTS,
        allocation._PLANS,
        hearing._LISTENERS,
        humans._ACTIVITIES,
        engines._PARSERS,
        phrasing._NAMES,
        modelfiles._ARRAYS,
        modelfiles._SCHEMAS,
        layout._LAYOUTS,
        rlenv._PICTURES,
        taskcache._KEYS,
        taskcache._WORLD_KEYS,
        robotq._MODELS,
        rl._ACTORS,
    ):
        cache.clear()


def test_a_layout_is_laid_out_once_per_task_content_and_cannot_be_written():
    from micobot.sim.layout import layout_task

    task = load_task("serve_dinner")
    layout = layout_task(task)
    assert layout_task(load_task("serve_dinner")) is layout
    assert layout_task(task, cell_m=0.25) is not layout
    with pytest.raises(ValueError, match="read-only"):
        layout.wall[0, 0] = not layout.wall[0, 0]


def test_a_pickled_cache_is_an_empty_one_of_the_same_size():
    cache: BoundedCache[int] = BoundedCache(3)
    cache.get("a", lambda: 1)
    copy = pickle.loads(pickle.dumps(cache))
    assert (copy.size, len(copy)) == (3, 0)
    assert copy.get("a", lambda: 2) == 2


def test_a_tasks_key_is_its_content_whichever_object_holds_it():
    from micobot.taskcache import task_key
    from micobot.taskfile import task_sha256

    task = load_task("pour_package")
    assert task_key(task) == task_key(load_task("pour_package")) == task_sha256(task)
    variant = task.model_copy(update={"alpha": task.alpha * 2})
    assert task_key(variant) == task_sha256(variant) != task_key(task)
