"""The client over HTTP: answers, tokens, the cache, retries, timeouts, the breaker, settings."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from micobot.errors import LLMConfigError
from micobot.llm import AnswerError, EngineUnavailable, LanguageModelError, LLMClient, ResponseCache
from micobot.llm.client import extract_json
from micobot.llm.settings import load_settings
from tests.llm.conftest import closed_port, fast
from tests.llm.server import Reply, serve

QUESTION = [
    {"role": "system", "content": "# micobot prompt test v1\nsay hi"},
    {"role": "user", "content": "INPUT:\n{}"},
]


def test_an_answer_comes_back_with_its_tokens_counted():
    with serve(lambda body: "hello there") as server:
        client = LLMClient(fast(server.base_url))
        assert client.complete("test", QUESTION) == "hello there"
    body = server.requests[0]
    assert body["model"] == "test-model"
    assert body["max_tokens"] == 512  # always sent
    assert body["messages"][-1]["content"] == "INPUT:\n{}"
    assert client.usage.calls == 1
    assert client.usage.tokens == 12  # the server's usage: 10 prompt + 2 completion


def test_a_reasoning_models_thinking_is_not_part_of_the_answer():
    text = '<think>Maybe {"act": "reject"}? No.</think>\n{"act": "accept"}'
    with serve(lambda body: text) as server:
        client = LLMClient(fast(server.base_url))
        assert client.complete("test", QUESTION) == '\n{"act": "accept"}'


def test_the_cache_answers_a_repeated_request_without_the_server(tmp_path: Path):
    with serve(lambda body: "cached words") as server:
        first = LLMClient(fast(server.base_url, cache_dir=tmp_path))
        assert first.complete("test", QUESTION) == "cached words"
        again = LLMClient(fast(server.base_url, cache_dir=tmp_path))
        assert again.complete("test", QUESTION) == "cached words"
        other = [*QUESTION[:1], {"role": "user", "content": 'INPUT:\n{"x": 1}'}]
        again.complete("test", other)
    assert len(server.requests) == 2  # the repeat was not sent; a different one was
    assert again.usage.cached == 1
    assert again.usage.calls == 1


def test_the_cache_key_covers_the_model_and_sampling():
    base = {"model": "a", "messages": QUESTION, "max_tokens": 10, "temperature": 0}
    keys = {
        ResponseCache.key(base),
        ResponseCache.key({**base, "model": "b"}),
        ResponseCache.key({**base, "temperature": 0.5}),
        ResponseCache.key({**base, "max_tokens": 11}),
    }
    assert len(keys) == 4
    assert ResponseCache.key(dict(reversed(base.items()))) == ResponseCache.key(base)


def test_http_429_is_retried_with_backoff_then_answered():
    replies = iter([Reply(status=429, headers=(("retry-after", "0"),)), Reply("fine")])
    with serve(lambda body: next(replies)) as server:
        client = LLMClient(fast(server.base_url, max_retries=2))
        assert client.complete("test", QUESTION) == "fine"
    assert len(server.requests) == 2


@pytest.mark.parametrize("status", [429, 500, 503])
def test_a_server_error_after_the_retries_is_engine_unavailable(status: int):
    with serve(lambda body: Reply(status=status, headers=(("retry-after", "0"),))) as server:
        client = LLMClient(fast(server.base_url, max_retries=1))
        with pytest.raises(EngineUnavailable, match=f"HTTP {status}"):
            client.complete("test", QUESTION)
    assert len(server.requests) == 2  # one retry
    assert client.usage.failures == 1


def test_a_hanging_server_is_cut_off_at_the_timeout():
    with serve(lambda body: Reply("late", delay_s=3.0)) as server:
        client = LLMClient(fast(server.base_url, timeout_s=0.3))
        start = time.perf_counter()
        with pytest.raises(EngineUnavailable, match="timeout"):
            client.complete("test", QUESTION)
        assert time.perf_counter() - start < 2.0


def test_a_closed_port_is_engine_unavailable():
    client = LLMClient(fast(closed_port()))
    with pytest.raises(EngineUnavailable, match="cannot reach"):
        client.complete("test", QUESTION)


def test_the_breaker_stops_calling_a_failing_server():
    with serve(lambda body: Reply(status=500)) as server:
        client = LLMClient(fast(server.base_url, breaker_after=2, breaker_cooldown_s=60))
        for _ in range(5):
            with pytest.raises(EngineUnavailable):
                client.complete("test", QUESTION)
    assert len(server.requests) == 2  # then the breaker answered at once
    assert client.usage.failures == 5


def test_the_breaker_closes_after_its_cooldown():
    now = [0.0]
    replies = iter([Reply(status=500), Reply("back")])
    with serve(lambda body: next(replies)) as server:
        client = LLMClient(
            fast(server.base_url, breaker_after=1, breaker_cooldown_s=10), clock=lambda: now[0]
        )
        with pytest.raises(EngineUnavailable):
            client.complete("test", QUESTION)
        with pytest.raises(EngineUnavailable):
            client.complete("test", QUESTION)  # open: not sent
        now[0] = 11.0
        assert client.complete("test", QUESTION) == "back"
    assert len(server.requests) == 2


def test_an_invalid_answer_is_fed_back_with_the_reason():
    replies = iter(["no json here", '{"n": 3}'])
    with serve(lambda body: next(replies)) as server:
        client = LLMClient(fast(server.base_url))

        def parse(text: str) -> int:
            return int(extract_json(text)["n"])

        assert client.ask("test", QUESTION, parse) == 3
    retry = server.requests[1]["messages"]
    assert retry[-2] == {"role": "assistant", "content": "no json here"}
    assert "holds no JSON object" in retry[-1]["content"]
    assert client.usage.invalid == 1


def test_ask_gives_up_after_its_tries():
    with serve(lambda body: "") as server:
        client = LLMClient(fast(server.base_url, tries=3))
        with pytest.raises(LanguageModelError, match="no valid answer in 3 tries"):
            client.ask("test", QUESTION, extract_json)
    assert len(server.requests) == 3


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ('{"a": 1}', {"a": 1}),
        ('Sure! ```json\n{"a": 2}\n``` hope that helps', {"a": 2}),
        ('The answer is {"a": 3}. {"b": 4}', {"a": 3}),
        ('{broken {"a": 5}', {"a": 5}),
    ],
)
def test_json_is_found_in_fences_and_prose(text: str, expected: dict[str, int]):
    assert extract_json(text) == expected


@pytest.mark.parametrize("text", ["", "   ", "no object", "[1, 2]", '{"a": '])
def test_no_json_object_is_an_answer_error(text: str):
    with pytest.raises(AnswerError):
        extract_json(text)


def test_settings_come_from_flags_then_environment_then_file(tmp_path: Path):
    config = tmp_path / "llm.yaml"
    config.write_text("model: from-file\nbase_url: http://file/v1\ntimeout_s: 5\n")
    env = {"MICOBOT_LLM_MODEL": "from-env", "OPENAI_API_KEY": "sk-openai"}
    s = load_settings({"base_url": "http://flag/v1", "model": None}, config=config, environ=env)
    assert (s.base_url, s.model, s.timeout_s, s.api_key) == (
        "http://flag/v1",
        "from-env",
        5,
        "sk-openai",
    )
    env["MICOBOT_LLM_API_KEY"] = "sk-micobot"
    assert load_settings(environ=env).api_key == "sk-micobot"
    assert "sk-micobot" not in repr(load_settings(environ=env))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("modle: x\n", "unknown setting 'modle'"),
        ("timeout_s: -1\n", "timeout_s"),
        ("- a list\n", "must be a mapping"),
        ("model: [unclosed\n", "not valid YAML"),
    ],
)
def test_a_bad_config_file_names_the_file_and_the_field(tmp_path: Path, text: str, message: str):
    config = tmp_path / "llm.yaml"
    config.write_text(text)
    with pytest.raises(LLMConfigError, match=message) as info:
        load_settings(config=config, environ={})
    assert str(config) in str(info.value) or "settings" in str(info.value)


def completion(message: object, usage: object = None) -> str:
    """A chat completion's JSON with ``message`` as its first choice's message."""
    body = {
        "id": "x",
        "object": "chat.completion",
        "created": 0,
        "model": "m",
        "choices": [{"index": 0, "message": message, "finish_reason": "stop"}],
    }
    if usage is not None:
        body["usage"] = usage
    return json.dumps(body)


@pytest.mark.parametrize(
    "reply",
    [
        Reply(raw="<html>502 Bad Gateway</html>", content_type="text/html"),
        Reply(raw="plain words", content_type="text/plain"),
        Reply(raw='{"choices": [{"message": '),  # broken JSON
        Reply(raw="[]"),
        Reply(raw="null"),
        Reply(raw='{"error": "oops"}'),  # an error, sent with status 200
        Reply(raw=json.dumps({"choices": []})),
        Reply(raw=json.dumps({"choices": "abc"})),
        Reply(raw=completion(None)),
        Reply(raw=completion({"role": "assistant", "content": 42})),
    ],
)
def test_a_malformed_response_is_a_failure_not_a_crash(reply: Reply, tmp_path: Path):
    with serve(lambda body: reply) as server:
        client = LLMClient(fast(server.base_url, cache_dir=tmp_path, breaker_after=2))
        for _ in range(3):
            with pytest.raises(EngineUnavailable):
                client.complete("test", QUESTION)
    assert client.usage.failures == 3
    assert len(server.requests) == 2  # malformed answers count towards the breaker
    assert not list(tmp_path.rglob("*.json"))  # and are never cached


def test_odd_but_usable_responses_are_read():
    replies = iter(
        [
            Reply(
                raw=completion({"role": "assistant", "content": "fine"}, {"total_tokens": "abc"})
            ),
            Reply(
                raw=completion(
                    {
                        "role": "assistant",
                        "content": [{"type": "text", "text": "a"}, {"type": "text", "text": "b"}],
                    }
                )
            ),
            Reply(raw=completion({"role": "assistant", "content": "x" * 100_000})),
        ]
    )
    with serve(lambda body: next(replies)) as server:
        client = LLMClient(fast(server.base_url))
        assert client.complete("test", QUESTION) == "fine"  # a bad usage count is ignored
        assert client.complete("test", QUESTION) == "ab"  # content parts are joined
        assert len(client.complete("test", QUESTION)) == 32_000  # a huge answer is cut
    assert client.usage.tokens == 0


def test_a_lone_surrogate_does_not_break_the_next_request(tmp_path: Path):
    surrogate = Reply(raw=completion({"role": "assistant", "content": "hi \ud800"}))
    with serve(lambda body: surrogate) as server:
        client = LLMClient(fast(server.base_url, cache_dir=tmp_path))
        text = client.complete("test", QUESTION)
        again = client.complete("test", [*QUESTION, {"role": "assistant", "content": text}])
    assert text == "hi ?"
    assert again == "hi ?"
    assert not list(tmp_path.rglob("*.tmp"))


def test_deeply_nested_json_is_an_answer_error():
    with pytest.raises(AnswerError, match="nested too deeply"):
        extract_json('{"a": ' + "[" * 100_000)


def test_an_unwritable_cache_is_noted_not_fatal(tmp_path: Path):
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    with serve(lambda body: "ok") as server:
        client = LLMClient(fast(server.base_url, cache_dir=blocked))
        assert client.complete("test", QUESTION) == "ok"
    assert any("cache: cannot write" in m for m in client.usage.messages)


def test_a_new_episode_leaves_the_breaker_open():
    with serve(lambda body: Reply(status=500)) as server:
        client = LLMClient(fast(server.base_url, breaker_after=1, breaker_cooldown_s=600))
        for _ in range(2):
            with pytest.raises(EngineUnavailable):
                client.complete("test", QUESTION)
        client.reset()  # what run_episode does first: the usage only
        with pytest.raises(EngineUnavailable):
            client.complete("test", QUESTION)
    assert len(server.requests) == 1  # a dead server is not waited on again per episode
    assert client.usage.failures == 1


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("base_url", "http://[::1", "not a URL"),
        ("base_url", "127.0.0.1:8080/v1", "http://"),
        ("api_key", "sk-…", "HTTP header"),
    ],
)
def test_settings_that_would_fail_mid_episode_are_refused_up_front(
    field: str, value: str, message: str
):
    with pytest.raises(LLMConfigError, match=message):
        load_settings({field: value}, environ={})


def test_the_cache_folder_may_start_with_the_home_folder():
    assert "~" not in str(load_settings({"cache_dir": "~/.cache/m"}, environ={}).cache_dir)
