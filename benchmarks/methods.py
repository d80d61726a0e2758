"""MICoBot against the plain first policy: success per human helpfulness, on the paper's tasks.

40 seeds per cell, half positive and half negative mood, human initiative 0.1, the learned
Q_R; both methods meet the same simulated people (the same seeds).

    python benchmarks/methods.py [--seeds 40]
"""

from __future__ import annotations

from typing import Annotated

import typer

from micobot.interaction import RobotPolicy
from micobot.program.sandbox import Sandbox
from micobot.robot import AskForHelpPolicy, MicobotPolicy
from micobot.sim import Collaboration, HumanProfile, Mood, OfflineHuman, layout_task, run_episode
from micobot.taskfile import load_task

HELP = (0.0, 0.3, 0.7, 1.0)


def main(seeds: Annotated[int, typer.Option(help="Episodes per cell.")] = 40) -> None:
    print("| task | method | " + " | ".join(f"p_help {p:g}" for p in HELP) + " |")
    print("|---|---|" + "---:|" * len(HELP))
    with Sandbox() as box:
        for name in ("pour_package", "assemble_car", "pack_gift_box"):
            task = load_task(name)
            layout = layout_task(task)
            policies: dict[str, RobotPolicy] = {
                "micobot": MicobotPolicy(task, runner=box),
                "ask": AskForHelpPolicy(task),
            }
            for method, policy in policies.items():
                cells = []
                for p in HELP:
                    won = 0
                    for seed in range(seeds):
                        mood = Mood.POSITIVE if seed % 2 else Mood.NEGATIVE
                        human = OfflineHuman(HumanProfile(p_help=p, mood=mood, initiative=0.1))
                        won += bool(
                            run_episode(Collaboration(task, layout, human), policy, seed).summary[
                                "success"
                            ]
                        )
                    cells.append(f"{won}/{seeds}")
                print(f"| {name} | {method} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    typer.run(main)
