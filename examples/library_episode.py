"""Use micobot as a library: your task file, your simulated person, your robot's executor.

Run from the repository root:

    .venv/bin/python examples/library_episode.py

It plays one MICoBot episode on the documented example task (examples/tea_for_two.yaml)
against the calibrated simulated person (micobot.people: it hears the robot's words, not
its acts), with a stand-in for a real robot's stack: a
`PhysicalExecutor` whose every action succeeds after a fixed time and is printed, as a
robot driver would execute and report it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from micobot.executors import Outcome, Status
from micobot.people import make_person
from micobot.program.sandbox import Sandbox
from micobot.robot import MicobotPolicy
from micobot.sim import Collaboration, HumanProfile, Mood, layout_task, run_episode
from micobot.task import Step
from micobot.taskfile import load_task


class PrintingRobot:
    """A stand-in for a real robot: it "executes" each step and reports success."""

    def __init__(self) -> None:
        self.done: list[str] = []

    def reset(self, rng: np.random.Generator) -> None:
        self.done.clear()

    def execute(self, step: Step, travel_s: float) -> Outcome:
        print(
            f"  [robot driver] step {step.number}: {step.primitive} ({travel_s:.0f} s of driving)"
        )
        self.done.append(str(step.primitive))
        return Outcome(Status.SUCCESS, travel_s + step.robot.duration_s)


def main() -> dict[str, object]:
    task = load_task(Path(__file__).with_name("tea_for_two.yaml"))
    robot = PrintingRobot()
    person = make_person("calibrated", HumanProfile(p_help=0.7, mood=Mood.POSITIVE))
    world = Collaboration(task, layout_task(task), person, robot=robot)
    with Sandbox() as sandbox:
        result = run_episode(world, MicobotPolicy(task, runner=sandbox), seed=1)
    for line in result.dialog():
        print(f"{line['speaker']:>5} ({line['act']}): {line['text']}")
    print(
        {k: result.summary[k] for k in ("success", "termination", "human_steps", "turns", "faults")}
    )
    return result.summary


if __name__ == "__main__":  # the sandbox's worker process needs this guard
    main()
