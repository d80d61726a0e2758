"""A real person as the partner: the TerminalHuman seam, `micobot chat` in a pseudo-terminal,
and the plan as the person sees it (done, planned or open, and by whom)."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

import pexpect
import pytest

from micobot.agent import Agent
from micobot.interaction import Termination, TurnReport
from micobot.person import QuitChat, StepState, TerminalHuman, plan_progress, plan_tree
from micobot.program.sandbox import Sandbox
from micobot.robot import MicobotPolicy
from micobot.sim import Collaboration, layout_task, run_episode
from micobot.taskfile import load_task

TASK = load_task("pour_package")


def scripted(lines: list[str]):
    shown: list[str] = []
    queue = list(lines)

    def read(prompt: str) -> str:
        return queue.pop(0) if queue else ""

    return TerminalHuman(read, shown.append, lambda: "STATE"), shown


def test_a_typed_acceptance_makes_the_avatar_do_the_steps():
    shown: list[str] = []
    asked_state: list[bool] = []

    def read(prompt: str) -> str:
        if not asked_state:
            asked_state.append(True)
            return "/state"
        return "sure, I'll do it" if shown and shown[-1].startswith("robot: ") else ""

    person = TerminalHuman(read, shown.append, lambda: "STATE")
    with Sandbox() as box:
        sim = Collaboration(TASK, layout_task(TASK), person)
        result = run_episode(sim, MicobotPolicy(TASK, runner=box), 0)
    assert "STATE" in shown
    assert any(line.startswith("robot: ") for line in shown)
    assert result.summary["success"]
    # The robot asks for the abstract step Eq. 1 gives the person (fetching the scissors
    # and cutting the package open); the typed yes gives both to the avatar.
    assert result.summary["human_steps"] == 2
    said = [e for e in result.events if e.speaker.value == "human" and e.kind == "say"]
    assert [e.text for e in said] == ["sure, I'll do it"]


def test_quit_ends_the_episode():
    person, _ = scripted(["/quit"])
    sim = Collaboration(TASK, layout_task(TASK), person)
    with Sandbox() as box, pytest.raises(QuitChat):
        run_episode(sim, MicobotPolicy(TASK, runner=box), 0)


def test_long_lines_are_cut():
    person, _ = scripted(["x" * 10_000])
    person.max_chars = 50
    sim = Collaboration(TASK, layout_task(TASK), person)
    sim.reset(0)
    from micobot.interaction import RobotAction

    sim.step(RobotAction.wait())
    assert all(len(e.text) <= 50 for e in sim.events if e.speaker.value == "human")


def test_chat_in_a_pseudo_terminal_to_success(tmp_path: Path):
    records = chat_to_the_end(tmp_path)
    assert records[-1]["summary"]["llm_calls"] == 0


def test_chat_on_the_llm_engine_to_success(tmp_path: Path):
    from micobot.taskfile import load_task
    from tests.llm.server import Faithful, serve

    with serve(Faithful(load_task("pour_package"))) as server:
        records = chat_to_the_end(tmp_path, "--engine", "llm", "--llm-base-url", server.base_url)
    assert set(server.prompts()) >= {"understand", "speak", "helpfulness", "metaplanner"}
    assert records[-1]["summary"]["llm_calls"] == len(server.requests)


def chat_to_the_end(tmp_path: Path, *flags: str) -> list[dict[str, Any]]:
    """Play `micobot chat` in a pseudo-terminal, agreeing to every request; return the log."""
    log = tmp_path / "chat.jsonl"
    args = ["-m", "micobot", "chat", "--task", "pour_package", "--seed", "0", "--log", str(log)]
    child = pexpect.spawn(
        sys.executable,
        [*args, *flags],
        encoding="utf-8",
        timeout=60,
        env={"COLUMNS": "200", "NO_COLOR": "1", "PATH": "/usr/bin:/bin"},
    )
    child.expect("you> ")
    child.sendline("/state")
    child.expect("p_H")
    for _ in range(20):
        index = child.expect(["you> ", pexpect.EOF])
        if index == 1:
            break
        asked = "?" in (child.before or "").splitlines()[-1] if child.before else False
        child.sendline("ok, I will do that" if asked else "")
    output = child.before or ""
    child.close()
    assert "success" in output
    records = [json.loads(line) for line in log.read_text().splitlines()]
    assert records[-1]["summary"]["success"] is True
    return records


def test_quit_in_the_chat_ends_the_transcript_with_a_record(tmp_path: Path):
    log = tmp_path / "chat.jsonl"
    child = pexpect.spawn(
        sys.executable,
        ["-m", "micobot", "chat", "--task", "pour_package", "--log", str(log)],
        encoding="utf-8",
        timeout=60,
        env={"COLUMNS": "200", "NO_COLOR": "1", "PATH": "/usr/bin:/bin"},
    )
    child.expect("you> ")
    child.sendline("/quit")
    child.expect(pexpect.EOF)
    child.close()
    assert child.exitstatus == 0
    last = json.loads(log.read_text().splitlines()[-1])
    assert last["ended"] == "quit"


def _chat(log: Path) -> pexpect.spawn:
    env = {"COLUMNS": "200", "NO_COLOR": "1", "PATH": "/usr/bin:/bin"}
    if "PYTHONPATH" in os.environ:  # the code under test, not only the installed one
        env["PYTHONPATH"] = os.environ["PYTHONPATH"]
    return pexpect.spawn(
        sys.executable,
        ["-m", "micobot", "chat", "--task", "pour_package", "--log", str(log)],
        encoding="utf-8",
        timeout=60,
        env=env,
    )


def test_ctrl_c_in_the_chat_ends_it_cleanly_and_keeps_the_transcript(tmp_path: Path):
    log = tmp_path / "chat.jsonl"
    child = _chat(log)
    child.expect("you> ")
    child.sendintr()  # Ctrl-C at the terminal: the whole foreground group, workers too
    child.expect(pexpect.EOF)
    child.close()
    out = child.before or ""
    assert "Traceback" not in out
    assert "KeyboardInterrupt" not in out
    assert f"the transcript so far is in {log}" in " ".join(out.split())
    assert child.exitstatus == 130
    last = json.loads(log.read_text().splitlines()[-1])
    assert last["ended"] == "interrupted"


def test_an_unknown_slash_word_is_answered_by_the_chat_not_sent_to_the_robot():
    person, shown = scripted(["/plan", "/exit now", "/quit"])
    sim = Collaboration(TASK, layout_task(TASK), person)
    with Sandbox() as box, pytest.raises(QuitChat):
        run_episode(sim, MicobotPolicy(TASK, runner=box), 0)
    answers = [line for line in shown if "is not a command here" in line]
    assert [a.split()[0] for a in answers] == ["/plan", "/exit"]
    assert "/help" in answers[0]
    assert not [e for e in sim.events if e.speaker.value == "human" and e.kind == "say"]


@pytest.mark.parametrize(("line", "command"), [("/plan", True), ("/", False), ("/ yes", False)])
def test_what_counts_as_a_command(line: str, command: bool):
    from micobot.person import _is_command

    assert _is_command(line) is command


# -- the plan as the person sees it ----------------------------------------


def test_done_steps_keep_their_agent_and_the_allocation_plans_the_rest():
    done = (Agent.ROBOT, Agent.ROBOT, None, None, None)
    rows = plan_progress(TASK, done, 2, TurnReport(allocation="HHR", allocation_from=3))
    assert [r.state for r in rows] == [StepState.DONE] * 2 + [StepState.PLANNED] * 3
    assert [r.agent for r in rows] == [
        Agent.ROBOT,
        Agent.ROBOT,
        Agent.HUMAN,
        Agent.HUMAN,
        Agent.ROBOT,
    ]
    assert [r.next for r in rows] == [False, False, True, False, False]
    assert [r.abstract for r in rows] == [0, 0, 1, 1, 2]
    assert rows[2].primitive == "pickplace(scissors, coffee_table)"


def test_steps_outside_the_allocation_are_open():
    rows = plan_progress(TASK, (None,) * 5, 0, TurnReport())
    assert all(r.state is StepState.OPEN and r.agent is None for r in rows)


def test_the_allocation_starts_where_the_report_says_else_at_the_next_step():
    assert TurnReport(allocation="HR", allocation_from=4).allocation_start(3) == 3
    assert TurnReport().allocation_start(2) == 2
    rows = plan_progress(TASK, (None,) * 5, 0, TurnReport(allocation="HR", allocation_from=4))
    assert [r.state for r in rows] == [StepState.OPEN] * 3 + [StepState.PLANNED] * 2


def test_plan_tree_renders_the_progress():
    report = TurnReport(p_help=0.42, allocation="RHHR", allocation_from=2)
    text = plan_tree(TASK, (Agent.ROBOT, None, None, None, None), 1, report)
    assert "p_H (the robot's estimate that you help when asked): 0.42" in text
    assert "1. bring the bowl to the coffee table  [done by the robot]" in text
    assert "2. bring the package to the coffee table  [robot (planned), next]" in text
    assert "3. bring the scissors to the coffee table  [you (planned)]" in text
    assert "pickplace" not in text


def test_a_player_who_refuses_every_request_ends_on_refused_twice_with_nothing_done(
    tmp_path: Path,
):
    """Refusals without a "no" are refusals: the robot cannot cut the package, the player
    refuses it twice in their own words, and the episode ends there, no step of theirs done."""
    log = tmp_path / "chat.jsonl"
    args = ["-m", "micobot", "chat", "--task", "pour_package", "--seed", "0", "--log", str(log)]
    child = pexpect.spawn(
        sys.executable,
        args,
        encoding="utf-8",
        timeout=60,
        env={"COLUMNS": "200", "NO_COLOR": "1", "PATH": "/usr/bin:/bin"},
    )
    refusals = iter(["Forget it.", "I'd love to, but I'm cooking.", "I refuse.", "Definitely not."])
    for _ in range(30):
        index = child.expect(["you> ", pexpect.EOF])
        if index == 1:
            break
        asked = "?" in (child.before or "").splitlines()[-1] if child.before else False
        child.sendline(next(refusals, "Not happening.") if asked else "")
    output = child.before or ""
    child.close()
    assert Termination.HUMAN_REFUSED_TWICE.words in output  # the ending, in words
    summary = [json.loads(line) for line in log.read_text().splitlines()][-1]["summary"]
    assert summary["termination"] == "human_refused_twice"
    assert summary["human_steps"] == 0
