"""Whole episodes of the plain ask-for-help policy with the offline human."""

from __future__ import annotations

import pytest

from micobot.interaction import Termination
from micobot.robot import AskForHelpPolicy
from micobot.sim import (
    Collaboration,
    EpisodeResult,
    HumanProfile,
    OfflineHuman,
    layout_task,
    run_episode,
)
from micobot.taskfile import load_task

# Measured with the seeds below: pour_package 17/20, assemble_car 20/20, pack_gift_box
# 17/20 (every failure an unrecoverable robot step: the pour, the toy car or the bow).
MIN_SUCCESS = {"pour_package": 0.75, "assemble_car": 0.9, "pack_gift_box": 0.75}


def episodes(task_name: str, seeds: range, profile: HumanProfile) -> list[EpisodeResult]:
    task = load_task(task_name)
    layout = layout_task(task)
    out = []
    for seed in seeds:
        human = OfflineHuman(profile)
        sim = Collaboration(task, layout, human)
        out.append(run_episode(sim, AskForHelpPolicy(task), seed))
    return out


@pytest.mark.parametrize("task_name", sorted(MIN_SUCCESS))
def test_a_helpful_human_makes_most_episodes_succeed(task_name):
    results = episodes(task_name, range(20), HumanProfile(p_help=1.0, initiative=0.0))
    rate = sum(r.summary["success"] for r in results) / len(results)
    assert rate >= MIN_SUCCESS[task_name], rate
    for r in results:
        s = r.summary
        # The human always agrees, so the only way to fail is a robot step that cannot be
        # retried; the robot never tries a step it cannot do.
        assert s["termination"] in ("success", "irrecoverable_failure"), s
        assert s["initial_acceptance"] in (None, 1.0)
        if s["success"]:
            assert s["steps_completed"] == s["steps_total"]
            assert s["human_steps"] >= 1  # every task has a step only the human can do


@pytest.mark.parametrize(
    "profile",
    [
        HumanProfile(p_help=0.0, initiative=0.0),
        HumanProfile(p_help=0.0, initiative=0.0, explain_bonus=0.0, split_bonus=0.0),
    ],
)
def test_nobody_opens_the_package_when_the_human_never_helps(profile):
    """The first policy asks plainly; a human with p_help = 0 and no initiative never agrees."""
    results = episodes("pour_package", range(30), profile)
    for r in results:
        s = r.summary
        assert s["success"] is False
        assert s["steps_completed"] <= 3  # step 4 (cut the package open) is never done
        assert s["human_steps"] == 0
        assert s["human_effort_s"] == 0.0
        assert s["initial_acceptance"] in (None, 0.0)
        assert s["termination"] in ("human_refused_twice", "irrecoverable_failure"), s
    assert sum(r.summary["termination"] == "human_refused_twice" for r in results) >= 25


@pytest.mark.parametrize("task_name", ["pour_package", "assemble_car", "pack_gift_box"])
def test_summary_fields_exist_and_agree(task_name):
    profiles = [
        HumanProfile(p_help=0.5, initiative=0.3, silence=0.2),
        HumanProfile(p_help=0.9, initiative=0.0),
    ]
    terminations = {t.value for t in Termination}
    for profile in profiles:
        for r in episodes(task_name, range(8), profile):
            s = r.summary
            assert {
                "task",
                "success",
                "termination",
                "steps_completed",
                "steps_total",
                "human_steps",
                "human_share",
                "human_effort_s",
                "robot_busy_s",
                "time_s",
                "turns",
                "help_requests",
                "initial_acceptance",
                "acceptance_after_negotiation",
                "robot_initiated",
                "human_initiated",
                "initiative_shifts",
                "seed",
            } <= set(s)
            assert s["task"] == task_name
            assert s["termination"] in terminations
            assert s["success"] is (s["termination"] == "success")
            assert 0 <= s["steps_completed"] <= s["steps_total"]
            assert s["steps_total"] == len(load_task(task_name).steps)
            assert 0 <= s["human_steps"] <= s["steps_completed"]
            assert 0.0 <= s["human_share"] <= 1.0
            if s["steps_completed"]:
                assert s["human_share"] == pytest.approx(s["human_steps"] / s["steps_completed"])
            assert (s["human_effort_s"] > 0) == (s["human_steps"] > 0)
            assert s["time_s"] >= s["robot_busy_s"] >= 0
            assert 1 <= s["turns"] <= 4 * s["steps_total"]
            if s["termination"] == "max_steps":
                assert s["turns"] == 4 * s["steps_total"]
            for key in ("initial_acceptance", "acceptance_after_negotiation"):
                assert s[key] is None or 0.0 <= s[key] <= 1.0
            if s["initial_acceptance"] is not None:
                assert s["acceptance_after_negotiation"] >= s["initial_acceptance"]
            assert s["initiative_shifts"] <= max(0, s["robot_initiated"] + s["human_initiated"] - 1)
            done = sum(e.kind == "do" for e in r.events)
            assert done == s["steps_completed"]
            assert (
                sum(e.kind == "do" and e.speaker.value == "human" for e in r.events)
                == (s["human_steps"])
            )
