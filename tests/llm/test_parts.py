"""Each language-model part over HTTP: its answer is used when valid, fed back when not,
and the offline engine's answer is used (and counted) when the model gives none."""

from __future__ import annotations

import json

import numpy as np
import pytest

from micobot.allocation import Allocator
from micobot.dialog.acts import HumanAct
from micobot.dialog.phrasing import TemplateGeneration
from micobot.dialog.understanding import OfflineParser
from micobot.helpfulness import BetaSentimentHelpfulness
from micobot.interaction import Move
from micobot.llm import LanguageModelError, LLMClient
from micobot.llm.allocator import LLMAllocator
from micobot.llm.generation import LLMGeneration
from micobot.llm.helpfulness import LLMHelpfulness
from micobot.llm.human import LLMHumanPhrasing
from micobot.llm.metaplanner import CountedFallback, LLMMetaPlanner, read_program
from micobot.llm.prompts import PROMPTS, prompt, read_input
from micobot.llm.understanding import LLMParser
from micobot.planner import MicobotPlanner
from micobot.program.metaplanner import Context, OfflineMetaPlanner, offline_strategy
from micobot.program.sandbox import Sandbox
from micobot.qfunctions import HumanQ, PriorRobotQ
from micobot.task import Task
from micobot.world import World
from tests.llm.conftest import fast
from tests.llm.server import Faithful, Reply, last_input, serve


def scripted(*texts: str):
    """A script answering ``texts`` in turn (the last one ever after)."""
    queue = list(texts)

    def script(body):
        return queue.pop(0) if len(queue) > 1 else queue[0]

    return script


@pytest.mark.parametrize("name", PROMPTS)
def test_every_prompt_loads_with_its_examples_and_a_versioned_header(name: str):
    p = prompt(name)
    messages = p.messages({"x": 1})
    assert messages[0]["content"].startswith(f"# micobot prompt {name} v{p.version}\n")
    assert len(p.examples) >= 2
    assert read_input(messages[-1]["content"]) == {"x": 1}
    assert [m["role"] for m in messages[1:]] == ["user", "assistant"] * len(p.examples) + ["user"]


def test_the_metaplanner_prompt_has_many_examples_and_the_default_strategy():
    p = prompt("metaplanner")
    assert len(p.examples) >= 12
    assert offline_strategy().strip().splitlines()[0] in p.system
    for _, answer in p.examples:
        read_program(answer)  # every example answer is itself a valid program


# -- understanding ------------------------------------------------------------------------


def test_the_parser_uses_the_models_reading(task: Task):
    answer = json.dumps({"act": "propose_split", "robot_steps": [3], "human_steps": [4]})
    with serve(scripted(answer)) as server:
        parser = LLMParser(task, LLMClient(fast(server.base_url)))
        heard = parser.parse("hmm, whatever works", pending=[2, 3], next_step=2)
    assert (heard.act, heard.robot_steps, heard.human_steps) == (HumanAct.PROPOSE_SPLIT, (2,), (3,))
    sent = last_input(server.requests[0])
    assert sent["utterance"] == "hmm, whatever works"
    assert sent["pending"] == [3, 4]
    assert [s["step"] for s in sent["steps"]] == [1, 2, 3, 4, 5]


def test_the_models_confidence_comes_through_and_a_low_one_is_unclear(task: Task):
    sure = json.dumps({"act": "accept", "human_steps": [4], "confidence": 0.9})
    unsure = json.dumps({"act": "accept", "human_steps": [4], "confidence": 0.3})
    with serve(scripted(sure, unsure)) as server:
        parser = LLMParser(task, LLMClient(fast(server.base_url)))
        first = parser.parse("ok then", pending=[3], next_step=3)
        second = parser.parse("ok... I guess... no?", pending=[3], next_step=3)
    assert (first.act, first.human_steps, first.confidence) == (HumanAct.ACCEPT, (3,), 0.9)
    assert (second.act, second.human_steps) == (HumanAct.UNCLEAR, (3,))
    assert second.confidence == 0.3
    assert set(first.to_json()) == {"act", "robot_steps", "human_steps", "sentiment", "confidence"}


@pytest.mark.parametrize(
    ("bad", "reason"),
    [
        ('{"act": "dance"}', "act"),
        ('{"act": "accept", "human_steps": [4], "confidence": 2}', "confidence"),
        ('{"act": "accept", "human_steps": [9]}', "step 9 does not exist"),
        ('{"act": "accept", "human_steps": [1]}', "step 1 is already done"),
        ("I think they agree.", "no JSON object"),
        ('{"act": "propose_split", "robot_steps": [5], "human_steps": [5]}', "both"),
    ],
)
def test_an_invalid_reading_is_fed_back_then_a_valid_one_used(task: Task, bad: str, reason: str):
    good = json.dumps({"act": "accept", "robot_steps": [], "human_steps": [4]})
    with serve(scripted(bad, good)) as server:
        client = LLMClient(fast(server.base_url))
        heard = LLMParser(task, client).parse("ok", pending=[3], next_step=3)
    assert heard.act is HumanAct.ACCEPT
    assert heard.human_steps == (3,)
    assert reason in server.requests[1]["messages"][-1]["content"]
    assert client.usage.invalid == 1
    assert not client.usage.fallbacks


def test_the_parser_falls_back_to_the_offline_reading(task: Task):
    with serve(scripted("garbage")) as server:
        client = LLMClient(fast(server.base_url, tries=3))
        heard = LLMParser(task, client).parse("No, do it yourself.", pending=[3], next_step=3)
    offline = OfflineParser(task).parse("No, do it yourself.", pending=[3], next_step=3)
    assert heard == offline
    assert client.usage.fallbacks == {"nlu": 1}
    assert len(server.requests) == 3


# -- the meta-planner ----------------------------------------------------------------------


def planner(task: Task, meta, client: LLMClient) -> MicobotPlanner:
    world = World(task)
    return MicobotPlanner(
        Allocator(world, PriorRobotQ(world), HumanQ(world)),
        OfflineParser(task),
        BetaSentimentHelpfulness(),
        meta,
        Sandbox(),
        alpha=task.alpha,
        fallback_meta=CountedFallback(OfflineMetaPlanner(), client),
    )


def test_the_models_constraint_code_shapes_the_allocation(task: Task):
    """'At most one step for me' is beyond the offline parser; the model writes it."""
    code = '```python\n# allocation\nat_most("H", 0)\n```'
    with serve(scripted(code)) as server:
        client = LLMClient(fast(server.base_url))
        p = planner(task, LLMMetaPlanner(task, client), client)
        state = World(task).initial_state()
        p.turn("I can't help at all today, my back hurts.", state, 0, None)
    assert p.faults.faults == 0
    assert p.record is not None
    plan = p.record.plan
    # step 4 only the human can do, and its bundle (3-4) goes with it: at_most(H, 0) is
    # relaxed, and the steps outside that bundle, which the human could do, are the robot's
    assert "".join(a.value for a in plan.allocation) == "RRHHR"
    assert [str(c) for c in plan.relaxed] == ["H<=0"]
    assert "metaplanner" in server.prompts()


def test_silence_needs_no_model(task: Task):
    with serve(scripted("unused")) as server:
        client = LLMClient(fast(server.base_url))
        p = planner(task, LLMMetaPlanner(task, client), client)
        p.turn(None, World(task).initial_state(), 0, None)
    assert server.requests == []
    assert p.faults.faults == 0


@pytest.mark.parametrize(
    ("bad", "why"),
    [
        ("assign(4, 'H')", "no ```python block"),  # no fence
        ("```python\n# allocation\nassign(4, 'H'\n```", "syntax"),  # malformed code
        ("```python\n# allocation\nimport os\nos.system('true')\n```", "import"),  # sandbox
        ("```python\n# allocation\nassign(42, 'H')\n```", "steps are whole numbers"),
        (
            "```python\n# allocation\n```\n```python\n# selection\nask([1])\ndo_next()\n```",
            "exactly one",
        ),
    ],
)
def test_a_faulty_program_is_requeried_with_the_reason_then_the_offline_one_runs(
    task: Task, bad: str, why: str
):
    with serve(scripted(bad)) as server:
        client = LLMClient(fast(server.base_url))
        p = planner(task, LLMMetaPlanner(task, client), client)
        decision = p.turn("Sure, I'll do it.", World(task).initial_state(), 0, None)
    # 3 tries with the words, 2 without: the paper's recovery, every one fed back
    assert server.prompts().count("metaplanner") == 5
    assert why.lower() in server.requests[1]["messages"][-1]["content"].lower()
    assert p.faults.faults == 5
    assert client.usage.fallbacks == {"meta": 1}
    assert "fell back to the offline meta-planner" in p.faults.messages[-1]
    # the offline program's choice: "I'll do it" with nothing asked offers the step at hand,
    # which it takes up (thanks), or it acts or asks
    assert decision.move in (Move.DO_NEXT, Move.ASK, Move.ACCEPT)


def test_a_dead_server_skips_the_requeries(task: Task):
    with serve(lambda body: Reply(status=500)) as server:
        client = LLMClient(fast(server.base_url))
        p = planner(task, LLMMetaPlanner(task, client), client)
        p.turn("Sure.", World(task).initial_state(), 0, None)
    assert len(server.requests) == 1
    assert client.usage.fallbacks == {"meta": 1}


def test_a_selection_block_replaces_the_default_strategy():
    program = read_program("```python\n# allocation\n```\n```python\n# selection\nwait()\n```")
    assert program.selection.strip() == "# selection\nwait()"
    assert read_program("```python\n# allocation\n```").selection == offline_strategy()


# -- the robot's words -----------------------------------------------------------------


def test_the_robots_line_is_the_models(task: Task):
    with serve(scripted('{"say": "Would you be so kind as to open the package?"}')) as server:
        gen = LLMGeneration(task, LLMClient(fast(server.base_url)))
        line = gen.line(Move.ASK, (), (2, 3), np.random.default_rng(0))
    assert line == "Would you be so kind as to open the package?"
    sent = last_input(server.requests[0])
    assert sent["act"] == "ask_for_human_help"
    assert "package" in sent["human_steps"]


@pytest.mark.parametrize(
    "bad", ['{"say": ""}', '{"say": "' + "very " * 80 + 'long"}', '{"say": "```python"}', "{}"]
)
def test_a_bad_line_falls_back_to_the_template(task: Task, bad: str):
    with serve(scripted(bad)) as server:
        client = LLMClient(fast(server.base_url))
        line = LLMGeneration(task, client).line(Move.ASK, (), (4,), np.random.default_rng(1))
    template = TemplateGeneration(task).line(Move.ASK, (), (4,), np.random.default_rng(1))
    assert line == template
    assert client.usage.fallbacks == {"nlg": 1}
    assert client.usage.invalid == 3


# -- p_H -------------------------------------------------------------------------------


def test_p_help_is_the_models_number_clipped():
    with serve(scripted('{"p_help": 0.9}', '{"p_help": 0.0}')) as server:
        est = LLMHelpfulness(LLMClient(fast(server.base_url)))
        assert est.observe(HumanAct.ACCEPT, 0.3, answered_request=True, text="Sure!") == 0.9
        assert est.observe(HumanAct.REJECT, 0.0, answered_request=True, text="No.") == 0.02
    assert est.history == [0.9, 0.02]
    said = last_input(server.requests[1])["said"]
    assert [s["act"] for s in said] == ["accept", "reject"]
    assert said[1]["text"] == "No."


@pytest.mark.parametrize("bad", ['{"p_help": 1.5}', '{"p_help": "high"}', "maybe 70%"])
def test_a_bad_number_uses_the_offline_estimate(bad: str):
    with serve(scripted(bad)) as server:
        client = LLMClient(fast(server.base_url))
        est = LLMHelpfulness(client)
        got = est.observe(HumanAct.REJECT, 0.0, answered_request=True, text="No.")
    offline = BetaSentimentHelpfulness()
    assert got == offline.observe(HumanAct.REJECT, 0.0, answered_request=True)
    assert client.usage.fallbacks == {"p_help": 1}


# -- the simulated person's words ------------------------------------------------------


def test_the_person_says_the_models_words_and_falls_back_to_none():
    request = {
        "task": "t",
        "mood": "negative",
        "robot_said": "Could you?",
        "decision": "reject",
        "steps": "open the package",
        "robot_part": "",
    }
    with serve(scripted('{"say": "Not a chance."}', "")) as server:
        client = LLMClient(fast(server.base_url))
        phrasing = LLMHumanPhrasing(client)
        assert phrasing(request) == "Not a chance."
        assert phrasing(request) is None  # empty answers: the template's line
    assert last_input(server.requests[0]) == request
    assert client.usage.fallbacks == {"human": 1}


# -- the pure-LLM allocator ------------------------------------------------------------


def test_the_allocator_reads_and_checks_the_allocation(task: Task):
    with serve(scripted('{"allocation": "RRRRH"}', '{"allocation": "r r r h h"}')) as server:
        allocator = LLMAllocator(task, LLMClient(fast(server.base_url)))
        agents = allocator.allocate(World(task).initial_state(), 0, [("human", "hi")])
    assert "".join(a.value for a in agents) == "RRRHH"
    assert "cannot do step 4" in server.requests[1]["messages"][-1]["content"]
    sent = last_input(server.requests[0])
    assert sent["alpha"] == task.alpha
    assert sent["steps"][3]["robot_success"] == 0.0


def test_the_allocator_raises_when_every_answer_is_wrong(task: Task):
    with serve(scripted('{"allocation": "RH"}')):
        pass
    with serve(scripted('{"allocation": "RH"}')) as server:
        allocator = LLMAllocator(task, LLMClient(fast(server.base_url)))
        with pytest.raises(LanguageModelError):
            allocator.allocate(World(task).initial_state(), 3, [])
    assert "2 letters" not in server.requests[1]["messages"][-1]["content"]  # 2 were right


def test_faithful_answers_are_valid_for_every_prompt(task: Task):
    """The test server's own answers pass each part's checks (so episode tests test the
    episode, not the fake)."""
    with serve(Faithful(task)) as server:
        client = LLMClient(fast(server.base_url))
        LLMParser(task, client).parse("Sure, I'll open it.", pending=[2, 3], next_step=2)
        LLMGeneration(task, client).line(Move.PROPOSE_SPLIT, (2,), (3,), np.random.default_rng(0))
        LLMHelpfulness(client).observe(HumanAct.ACCEPT, 0.0, answered_request=True, text="ok")
        LLMAllocator(task, client).allocate(World(task).initial_state(), 0, [])
        meta = LLMMetaPlanner(task, client)
        parse = OfflineParser(task).parse("Sure, I'll open it.", pending=[2, 3], next_step=2)
        meta.write(Context(task, parse, (2, 3), None, "Sure, I'll open it."))
    assert client.usage.invalid == 0
    assert not client.usage.fallbacks


def test_every_metaplanner_example_runs_in_the_sandbox(task: Task):
    """The in-context examples are programs the sandbox accepts and whose calls make sense
    (their plans have pour_package's shape: 5 steps in 3 abstract steps)."""
    from micobot.program.api import ALLOCATION_API, constraints_from_calls

    with Sandbox() as box:
        for example, answer in prompt("metaplanner").examples:
            program = read_program(answer)
            calls = box.run(program.allocation, {"heard": example["heard"]}, ALLOCATION_API)
            constraints_from_calls(calls, task, said_at=1)
