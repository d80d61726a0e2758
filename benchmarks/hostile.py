"""Benchmark the host's work for the worst turn a program may ask for (issue 17).

A program may set at most 4 "at most" limits and 2T + 8 constraints; a turn's relaxation
weighs at most ``MAX_RELAX_CELLS`` DP states. This measures one turn of Eq. 1 under the
largest such programs on serve_dinner (37 steps), through the planner's own allocator:
the limits alone, and the limits with one conflicting ``assign`` per step, which makes the
relaxation try every constraint. Before the bounds, 41 calls cost 4.2 s of host CPU in one
turn and 40 limits asked numpy for 176 TiB.

    python benchmarks/hostile.py            # medians of 5 runs
    python benchmarks/hostile.py --runs 9

Timings are medians; run on a quiet machine.
"""

from __future__ import annotations

import statistics
import time
from typing import Annotated

import typer

from micobot.agent import Agent
from micobot.allocation import MAX_RELAX_CELLS, Allocator
from micobot.constraints import Assign, AtMost, Constraint
from micobot.errors import AllocationTooLarge
from micobot.qfunctions import HumanQ, PriorRobotQ
from micobot.taskfile import load_task
from micobot.world import World


def main(runs: Annotated[int, typer.Option(min=1)] = 5) -> None:
    task = load_task("serve_dinner")
    world = World(task)
    allocator = Allocator(world, PriorRobotQ(world), HumanQ(world))
    state = world.initial_state()
    n = len(task.steps)
    limits: list[Constraint] = [
        AtMost(Agent.HUMAN, 6, frozenset(range(i * 9, min(n, i * 9 + 9))), said_at=1)
        for i in range(4)
    ]
    conflicts: list[Constraint] = [Assign(s, Agent.HUMAN, said_at=2) for s in range(n)]
    print(f"serve_dinner, {n} steps; relaxation budget {MAX_RELAX_CELLS:,} states per turn")
    for name, constraints in (
        ("4 limits", limits),
        (f"4 limits + {n} conflicting assigns", limits + conflicts),
    ):
        seconds, outcome = [], ""
        for _ in range(runs):
            start = time.perf_counter()
            try:
                plan = allocator.allocate(state, alpha=10.0, p_help=0.5, constraints=constraints)
                outcome = f"{len(plan.relaxed)} relaxed"
            except AllocationTooLarge:
                outcome = "refused (over the budget)"
            seconds.append(time.perf_counter() - start)
        print(f"{name:>40}: median {statistics.median(seconds) * 1e3:8.1f} ms ({outcome})")


if __name__ == "__main__":
    typer.run(main)
