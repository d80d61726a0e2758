"""Contract checks and seeded random instances, for tests and benchmarks of any task.

What every built-in task passes, and what a user can run on their own task file:

- :func:`check_task`: the plan applies from the initial state, every step's goal holds
  after it, Q values are finite seconds, the exact allocator agrees with brute force on
  short plans, and the task survives a pickle round-trip;
- :func:`check_env`: the task's Gymnasium environment passes Gymnasium's checker, the same
  seed gives the same rollout, and a pickled environment continues identically.
"""

from __future__ import annotations

import pickle
import warnings
from typing import Any

import numpy as np
import yaml

from micobot.agent import Agent
from micobot.allocation import AllocationProblem, Allocator
from micobot.constraints import (
    Assign,
    AtMost,
    Bundle,
    Constraint,
    ConstraintSet,
    Forbid,
)
from micobot.qfunctions import HumanQ, PriorRobotQ
from micobot.task import Task
from micobot.taskfile import parse_task
from micobot.world import World


def check_task(task: Task, *, brute_force_up_to: int = 12) -> None:
    """Raise ``AssertionError`` when ``task`` breaks a contract every task must keep."""
    world = World(task)
    state = world.initial_state()
    human, robot = HumanQ(world), PriorRobotQ(world)
    for step in task.steps:
        for q in (human, robot):
            values = q.values(state, step, world.sites)
            assert np.all(np.isfinite(values)), (step.number, values)
            assert np.all(values <= 0), (step.number, values)
        state = world.apply(state, step.primitive, step=step)
        assert world.achieved(state, step.primitive), f"step {step.number} leaves its goal unmet"
    assert pickle.loads(pickle.dumps(task)) == task
    if len(task.steps) <= brute_force_up_to:
        dp = Allocator(world, robot, human, "dp")
        brute = Allocator(world, robot, human, "brute")
        bundles = ConstraintSet.for_task(task)
        for p_help in (1.0, 0.3):
            a, b = (
                solver.allocate(
                    world.initial_state(), alpha=task.alpha, p_help=p_help, constraints=bundles
                )
                for solver in (dp, brute)
            )
            assert a.allocation == b.allocation, (p_help, a, b)
            assert a.objective == b.objective, (p_help, a, b)


def check_env(task: Task | str, *, seeds: tuple[int, ...] = (0, 7)) -> None:
    """Raise ``AssertionError`` when the collaboration environment of ``task`` (a task, a
    built-in name or a task-file path) breaks Gymnasium's API, determinism or pickling.

    The robot's moves are scripted (do the next step twice, then ask for it), so the
    rollouts depend only on the seed.
    """
    from gymnasium.utils.env_checker import check_env as gymnasium_check

    from micobot.sim.env import CollabEnv

    with warnings.catch_warnings():  # a task outside the registry has no spec: nothing wrong
        warnings.filterwarnings("ignore", message=".*alternative render modes.*")
        gymnasium_check(CollabEnv(task, render_mode="rgb_array"))
    for seed in seeds:
        a, b = CollabEnv(task), CollabEnv(task)
        _same(a.reset(seed=seed), b.reset(seed=seed))
        steps = 0
        for k in range(4 * len(a.task.steps)):
            out_a, out_b = a.step(_scripted(a, k)), b.step(_scripted(b, k))
            _same(out_a, out_b)
            steps += 1
            if out_a[2] or out_a[3]:
                break
        assert steps >= 1, "an episode must last at least one step"
    env = CollabEnv(task, render_mode="rgb_array")
    env.reset(seed=seeds[0] if seeds else 0)
    for k in range(2):
        if env.sim.finished:
            break
        env.step(_scripted(env, k))
    clone = pickle.loads(pickle.dumps(env))
    assert clone is not env
    assert clone.sim.state == env.sim.state
    for k in range(2, 2 + 4 * len(env.task.steps)):
        if env.sim.finished:
            break
        _same(env.step(_scripted(env, k)), clone.step(_scripted(clone, k)))
        assert np.array_equal(env.render(), clone.render()), "the pictures differ"  # type: ignore[arg-type]


def _scripted(env: Any, k: int) -> dict[str, Any]:
    """Do the next step twice, then ask for it; ask for the steps the robot cannot do."""
    n, nxt = len(env.task.steps), env.sim.next_step
    human = np.zeros(n, dtype=np.int8)
    ask = k % 3 == 2 or nxt in env.sim.infeasible
    if ask and nxt < n:
        human[nxt] = 1
    return {
        "type": 1 if ask else 0,
        "human_steps": human,
        "robot_steps": np.zeros(n, dtype=np.int8),
        "text": "Could you please do the next step? Thank you!",
    }


def _same(a: tuple[Any, ...], b: tuple[Any, ...]) -> None:
    """Two ``reset`` or ``step`` results are equal, arrays element by element."""
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        if isinstance(x, dict):
            assert set(x) == set(y)
            for key in x:
                _same((x[key],), (y[key],))
        elif isinstance(x, np.ndarray):
            assert x.dtype == y.dtype, (x.dtype, y.dtype)
            assert np.array_equal(x, y), (x, y)
        else:
            assert x == y, (x, y)


def random_problem(
    rng: np.random.Generator, n_steps: int, n_places: int = 8, *, ties: bool = False
) -> AllocationProblem:
    """A random instance of Eq. 1 with ``n_steps`` steps over ``n_places`` places.

    With ``ties``, values are small integers, so that many allocations tie exactly.
    """
    shape = (n_steps, n_places)
    if ties:
        q_robot = -rng.integers(1, 6, shape).astype(float)
        q_human = -rng.integers(1, 4, shape).astype(float)
        weight = float(rng.integers(1, 3))
    else:
        q_robot = -rng.uniform(20.0, 200.0, shape)
        q_human = -rng.uniform(2.0, 40.0, shape)
        weight = float(rng.uniform(0.5, 40.0))
    last = rng.integers(0, 3)
    return AllocationProblem(
        q_robot=q_robot,
        q_human=q_human,
        end=rng.integers(0, n_places, n_steps),
        robot_at=int(rng.integers(0, n_places)),
        human_at=int(rng.integers(0, n_places)),
        human_weight=weight,
        last_doer=(None, Agent.ROBOT, Agent.HUMAN)[last],
    )


def random_constraints(
    rng: np.random.Generator, n_steps: int, count: int, *, infeasible_robot: float = 0.2
) -> list[Constraint]:
    """``count`` dialog constraints said in turn, plus hard "not R" on some steps.

    Bundles are contiguous ranges; ``AtMost`` limits are sometimes scoped to a few steps.
    Conflicts happen often enough that relaxation is exercised.
    """
    out: list[Constraint] = [
        Forbid(t, Agent.ROBOT, hard=True) for t in range(n_steps) if rng.random() < infeasible_robot
    ]
    for said_at in range(count):
        kind = rng.integers(0, 4)
        agent = Agent.ROBOT if rng.random() < 0.5 else Agent.HUMAN
        step = int(rng.integers(0, n_steps))
        if kind == 0:
            out.append(Assign(step, agent, said_at))
        elif kind == 1:
            out.append(Forbid(step, agent, said_at))
        elif kind == 2:
            scope = None
            if rng.random() < 0.4:
                scope = frozenset(
                    int(s) for s in rng.choice(n_steps, min(n_steps, 3), replace=False)
                )
            limit = int(rng.integers(0, max(1, n_steps // 2) + 1))
            out.append(
                AtMost(Agent.HUMAN if rng.random() < 0.8 else Agent.ROBOT, limit, scope, said_at)
            )
        else:
            length = int(rng.integers(2, 4))
            first = min(step, max(0, n_steps - length))
            out.append(Bundle(first, min(n_steps - 1, first + length - 1), said_at))
    return out


def random_task(rng: np.random.Generator, n_steps: int, name: str = "random_task") -> Task:
    """A valid task file of ``n_steps`` pick-and-place steps in one room, parsed."""
    n_furniture = int(rng.integers(2, 7))
    furniture = [
        {"name": f"f{i}", "room": "room", "position": [float(x), float(y)]}
        for i, (x, y) in enumerate(rng.uniform(0.5, 9.5, (n_furniture, 2)))
    ]
    n_objects = int(rng.integers(1, 5))
    objects = [
        {"name": f"o{i}", "on": f"f{rng.integers(0, n_furniture)}"} for i in range(n_objects)
    ]
    steps = []
    for _ in range(n_steps):
        success = float(rng.choice([0.0, 0.3, 0.6, 0.9]))
        steps.append(
            {
                "do": f"pickplace(o{rng.integers(0, n_objects)}, f{rng.integers(0, n_furniture)})",
                "human_s": float(rng.uniform(1.0, 30.0)),
                "robot": {"success": success, "duration_s": float(rng.uniform(10.0, 40.0))},
            }
        )
    plan: list[dict[str, object]] = []
    i = 0
    while i < n_steps:
        size = int(rng.integers(1, 4))
        plan.append({"name": f"part {len(plan) + 1}", "steps": steps[i : i + size]})
        i += size
    doc = {
        "name": name,
        "title": "A random task",
        "alpha": float(rng.uniform(0.3, 10.0)),
        "timeout_s": 120.0,
        "rooms": [{"name": "room", "corner": [0.0, 0.0], "size": [10.0, 10.0]}],
        "furniture": furniture,
        "objects": objects,
        "human": {"start": "f0"},
        "robot": {"start": [float(v) for v in rng.uniform(0.5, 9.5, 2)]},
        "plan": plan,
    }
    return parse_task(yaml.safe_dump(doc, sort_keys=False), f"{name}.yaml")
