"""Whole episodes on the LLM engine: the happy path, every kind of fault, the cache, and
the LLM-worded person keeping to their hidden helpfulness."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from micobot.dialog.acts import RobotAct, Speaker, Utterance
from micobot.engines import EngineChoice, Engines
from micobot.interaction import HumanView, Termination
from micobot.llm import LLMClient
from micobot.llm.human import LLMHumanPhrasing
from micobot.llm.prompts import prompt_id
from micobot.methods import build
from micobot.sim import Collaboration, HumanProfile, OfflineHuman, layout_task, run_episode
from micobot.task import Task
from micobot.world import World
from tests.llm.conftest import closed_port, fast
from tests.llm.server import Faithful, Reply, serve


def episode(
    task: Task,
    base_url: str,
    seed: int = 2,
    *,
    cache: Path | None = None,
    p_help: float = 0.7,
    **settings,
):
    engines = Engines(EngineChoice.of("llm"), fast(base_url, cache_dir=cache, **settings))
    policy = build("micobot", task, HumanProfile(), engines=engines).policy
    human = OfflineHuman(
        HumanProfile(p_help=p_help, initiative=0.1), phrasing=engines.human_phrasing()
    )
    sim = Collaboration(task, layout_task(task), human)
    return run_episode(sim, policy, seed, meter=engines.meter)


def test_an_episode_runs_on_the_llm_engine_through_every_part(task: Task, faithful):
    result = episode(task, faithful.base_url, p_help=1.0)
    s = result.summary
    assert s["success"]
    assert s["termination"] == "success"
    assert set(faithful.prompts()) == {"understand", "metaplanner", "speak", "helpfulness", "human"}
    assert s["llm_calls"] == len(faithful.requests) > 0
    assert s["llm_tokens"] > 10 * s["llm_calls"]
    assert s["llm_fallbacks"] == {}
    assert s["faults"] == 0
    robot_lines = [e.text for e in result.events if e.speaker is Speaker.ROBOT and e.kind == "say"]
    assert robot_lines
    assert all(
        line.startswith(("Could you", "I cannot", "How about", "Sure", "Thank"))
        for line in robot_lines
    )


def _garbage(body):
    return "Well, it depends."


def _empty(body):
    return ""


def _bad_json(body):
    return '{"act": "accept", "human_steps": [4'


def _bad_code(body):
    if prompt_id(body["messages"]) == "metaplanner":
        return "```python\n# allocation\nassign(4, 'H'\n```"
    return Faithful.__call__(_FAITHFUL, body)


def _sandboxed(body):
    if prompt_id(body["messages"]) == "metaplanner":
        return "```python\n# allocation\nopen('/etc/passwd').read()\n```"
    return Faithful.__call__(_FAITHFUL, body)


_FAITHFUL: Faithful


FAULTS: dict[str, tuple[Any, dict[str, Any]]] = {
    "garbage": (_garbage, {}),
    "empty": (_empty, {}),
    "invalid_json": (_bad_json, {}),
    "malformed_code": (_bad_code, {}),
    "code_the_sandbox_refuses": (_sandboxed, {}),
    "http_429": (
        lambda body: Reply(status=429, headers=(("retry-after", "0"),)),
        {"max_retries": 1},
    ),
    "http_500": (lambda body: Reply(status=500), {}),
    "hang_past_the_timeout": (lambda body: Reply("late", delay_s=2.0), {"timeout_s": 0.3}),
    "an_html_page": (lambda body: Reply(raw="<html>502</html>", content_type="text/html"), {}),
    "a_completion_with_no_message": (
        lambda body: Reply(raw='{"choices": [{"index": 0, "message": null}]}'),
        {},
    ),
}


@pytest.mark.parametrize("kind", [*FAULTS, "closed_port"])
def test_every_fault_is_survived_counted_and_reported(task: Task, kind: str):
    global _FAITHFUL
    _FAITHFUL = Faithful(task)
    if kind == "closed_port":
        s = episode(task, closed_port(), p_help=1.0).summary
    else:
        script, settings = FAULTS[kind]
        with serve(script) as server:
            s = episode(task, server.base_url, p_help=1.0, **settings).summary
        assert server.requests  # the faults really came from the server
    assert s["termination"] in {t.value for t in Termination}
    assert s["steps_completed"] >= 1  # the episode went on
    counted = s["llm_failures"] + s["llm_invalid"] + s["faults"]
    assert counted > 0
    assert s["llm_fallbacks"], s  # and which fall-backs were taken
    if kind in ("malformed_code", "code_the_sandbox_refuses"):
        assert set(s["llm_fallbacks"]) == {"meta"}
        assert s["faults"] >= 5
    if kind in (
        "http_500",
        "hang_past_the_timeout",
        "closed_port",
        "an_html_page",
        "a_completion_with_no_message",
    ):
        assert s["llm_failures"] >= 3  # until the breaker opened
        assert len(s["llm_fallbacks"]) >= 3  # every part did without the model


def test_a_second_identical_run_is_free_and_the_same(task: Task, faithful, tmp_path: Path):
    first = episode(task, faithful.base_url, seed=5, cache=tmp_path / "cache")
    sent = len(faithful.requests)
    again = episode(task, faithful.base_url, seed=5, cache=tmp_path / "cache")
    assert sent > 0
    assert len(faithful.requests) == sent
    total = first.summary["llm_calls"] + first.summary["llm_cached"]
    assert again.summary["llm_calls"] == 0
    assert again.summary["llm_cached"] == total
    strip = ("llm_calls", "llm_cached", "llm_tokens", "llm_seconds")
    assert {k: v for k, v in again.summary.items() if k not in strip} == {
        k: v for k, v in first.summary.items() if k not in strip
    }
    assert [e.to_json() for e in again.events] == [e.to_json() for e in first.events]


@pytest.mark.parametrize("p_help", [0.2, 0.8])
def test_the_llm_worded_person_keeps_to_their_hidden_helpfulness(
    task: Task, faithful, p_help: float
):
    """Plain requests answered through the model. The simulation draws each decision from
    p_help (docs/llm.md), so the acceptance rate follows it by construction; what can fail
    here is the path: a decision lost or changed in the model's wording (the robot's
    parser must read every line as the act decided), or a fall-back to the templates."""
    from micobot.dialog.understanding import OfflineParser

    client = LLMClient(fast(faithful.base_url))
    human = OfflineHuman(HumanProfile(p_help=p_help), phrasing=LLMHumanPhrasing(client))
    human.reset(task, np.random.default_rng(11))
    # the rules read the scripted wordings as decided; the verifier may ask back on some
    # ("No, I am busy. I will not ...", which the act model reads as a yes), which is no
    # decision lost in the wording
    parser = OfflineParser(task, verify=False)
    state = World(task).initial_state()
    accepted = understood = 0
    n = 150
    for i in range(n):
        ask = Utterance(
            Speaker.ROBOT, RobotAct.ASK_FOR_HELP, "Could you open the package?", (), (2, 3)
        )
        view = HumanView(task, state, 2, (None,) * 5, frozenset(), ask, None, None, i)
        turn = human.respond(view)
        accepted += bool(turn.commits)
        assert turn.utterance is not None
        heard = parser.parse(turn.utterance.text, pending=(2, 3), next_step=2)
        understood += heard.act == turn.utterance.act
    assert abs(accepted / n - p_help) < 0.1
    assert understood == n
    assert client.usage.fallbacks == {}
    assert client.usage.calls + client.usage.cached == n + 1
    assert json.dumps(human.answers)  # the answers are logged per request
