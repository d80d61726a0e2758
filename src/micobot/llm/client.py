"""The chat client every LLM-backed part shares: the ``openai`` package, a cache, a breaker.

One :class:`LLMClient` talks to one OpenAI-compatible server. It sends every request with
an explicit timeout and ``max_tokens``; the ``openai`` client retries connection errors,
timeouts, HTTP 429 and 5xx with exponential backoff. Its timeout only bounds silence, so
each question also has a wall-clock deadline (``LLMSettings.deadline_s``): the request
runs in a helper thread, and past the deadline the client gives up on it, counts a
failure and closes that connection pool (the helper thread then ends at the server's
next byte, or at the inactivity timeout). Each successful answer is stored in
an on-disk :class:`ResponseCache` keyed by the full request, so a rerun makes no requests
and gives the same episode. After ``breaker_after`` failed requests in a row the client
stops calling the server for a while and raises :class:`EngineUnavailable` at once, so the
parts fall back to the offline engine without waiting on a dead server every turn; the
breaker's state lasts across episodes (a new episode zeroes the usage only).

:meth:`LLMClient.ask` asks a question whose answer must pass a parser: an invalid answer
is shown back to the model with the parser's reason, up to ``tries`` times. :class:`Usage`
counts calls, tokens, seconds, faults and fall-backs, per episode.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from micobot.errors import AnswerError, EngineUnavailable, LanguageModelError, MalformedResponse
from micobot.llm.settings import LLMSettings

T = TypeVar("T")
Message = Mapping[str, str]

__all__ = [
    "AnswerError",
    "EngineUnavailable",
    "LLMClient",
    "LanguageModelError",
    "MalformedResponse",
    "ResponseCache",
    "Usage",
    "fell_back",
]


@dataclass
class Usage:
    """What one episode (or one command) cost and where the language model failed.

    Attributes:
        calls: Questions answered by the server (requests that got an answer).
        cached: Questions answered from the cache.
        tokens: Tokens the server reported (prompt + completion).
        seconds: Wall time spent waiting for the server.
        failures: Requests that failed after the client's retries (HTTP errors, timeouts,
            refused connections), and requests refused by the open breaker.
        invalid: Answers that failed validation and were fed back.
        fallbacks: Per part, the turns answered by the offline engine instead.
        messages: The latest fault messages, for the log.
    """

    calls: int = 0
    cached: int = 0
    tokens: int = 0
    seconds: float = 0.0
    failures: int = 0
    invalid: int = 0
    fallbacks: Counter[str] = field(default_factory=Counter)
    messages: list[str] = field(default_factory=list)

    def reset(self) -> None:
        self.calls = self.cached = self.tokens = self.failures = self.invalid = 0
        self.seconds = 0.0
        self.fallbacks = Counter()
        self.messages = []

    def note(self, message: str) -> None:
        self.messages = [*self.messages[-19:], message]

    def fallback(self, part: str, reason: str) -> None:
        """Record that ``part`` used the offline engine's answer this turn, and why."""
        self.fallbacks[part] += 1
        self.note(f"{part}: fell back to the offline engine ({reason})")

    def summary(self) -> dict[str, object]:
        return {
            "llm_fell_back": bool(self.fallbacks),
            "llm_calls": self.calls,
            "llm_cached": self.cached,
            "llm_tokens": self.tokens,
            "llm_seconds": round(self.seconds, 3),
            "llm_failures": self.failures,
            "llm_invalid": self.invalid,
            "llm_fallbacks": dict(sorted(self.fallbacks.items())),
            "llm_messages": list(self.messages[-5:]),
        }


def fell_back(summary: Mapping[str, Any]) -> bool:
    """Whether any language part of an episode (its summary) used the offline engine in
    its place."""
    return bool(summary.get("llm_fell_back") or summary.get("llm_fallbacks"))


class ResponseCache:
    """Answers on disk, one JSON file per request, keyed by the request's SHA-256.

    Writes are atomic (a temporary file renamed into place), so worker processes may share
    one folder. The key covers the model, the messages and every sampling parameter; the
    server's address and the API key are not part of it.
    """

    def __init__(self, folder: Path) -> None:
        self.folder = folder

    @staticmethod
    def key(request: Mapping[str, Any]) -> str:
        canonical = json.dumps(request, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
        return hashlib.sha256(canonical.encode("utf-8")).hexdigest()

    def _path(self, key: str) -> Path:
        return self.folder / key[:2] / f"{key}.json"

    def get(self, key: str) -> dict[str, Any] | None:
        """The stored answer, or ``None``. An entry that is not a record micobot writes (a
        text of at most :data:`MAX_ANSWER` characters, a whole number of tokens) is evicted:
        the cache is read as untrusted as the server."""
        path = self._path(key)
        try:
            raw = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return None
        except (OSError, ValueError):
            self.evict(key)
            return None
        try:
            data = json.loads(raw)
        except (ValueError, RecursionError):
            data = None
        valid = (
            isinstance(data, dict)
            and isinstance(data.get("text"), str)
            and len(data["text"]) <= MAX_ANSWER
            and type(data.get("tokens", 0)) is int
        )
        if not valid:
            self.evict(key)
            return None
        assert isinstance(data, dict)
        return data

    def evict(self, key: str) -> None:
        """Forget one answer (it was malformed, or what it said faulted downstream)."""
        with contextlib.suppress(OSError):
            self._path(key).unlink(missing_ok=True)

    def put(self, key: str, request: Mapping[str, Any], text: str, tokens: int) -> None:
        path = self._path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        record = {"request": request, "text": text, "tokens": tokens}
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as handle:
                json.dump(record, handle, ensure_ascii=False)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise


class LLMClient:
    """Chat completions from one OpenAI-compatible server.

    Args:
        settings: Where the server is and how to call it.
        cache: Where answers are kept (``settings.cache_dir`` by default; ``None`` there
            means no cache).
        clock: Seconds, for the breaker (``time.monotonic``).
    """

    def __init__(
        self,
        settings: LLMSettings,
        *,
        cache: ResponseCache | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.settings = settings
        self.cache = cache or (ResponseCache(settings.cache_dir) if settings.cache_dir else None)
        self.usage = Usage()
        self._openai = self._new_openai()
        self._clock = clock
        self._failed_in_a_row = 0
        self._open_until = float("-inf")
        self._asked: dict[str, list[Message]] = {}

    def _new_openai(self) -> Any:
        import openai

        s = self.settings
        return openai.OpenAI(
            base_url=s.base_url, api_key=s.api_key, timeout=s.timeout_s, max_retries=s.max_retries
        )

    def _create(self, body: Mapping[str, Any]) -> Any:
        """``chat.completions.create`` within the wall-clock deadline.

        Raises:
            DeadlinePassed: when no whole answer came within the deadline.
        """
        return self._within_deadline(lambda client: client.chat.completions.create(**body))

    def _within_deadline(self, ask: Callable[[Any], T]) -> T:
        deadline = self.settings.request_deadline_s
        client, done = self._openai, threading.Event()
        answers: list[T] = []
        errors: list[BaseException] = []

        def call() -> None:
            try:
                answers.append(ask(client))
            except BaseException as exc:  # handed to the caller's thread
                errors.append(exc)
            finally:
                done.set()

        threading.Thread(target=call, name="micobot-llm-request", daemon=True).start()
        if not done.wait(deadline):
            # give the stuck request up: a fresh pool for the next one, and this one's
            # connections closed (off this thread, which must not wait on it)
            self._openai = self._new_openai()
            threading.Thread(target=client.close, name="micobot-llm-close", daemon=True).start()
            raise DeadlinePassed(f"no whole answer within the {deadline:g} s deadline")
        if errors:
            raise errors[0]
        return answers[0]

    def check(self) -> None:
        """Make sure the server can be reached before a run relies on it: one ``GET
        /models`` within the deadline. Any HTTP answer will do (some servers do not list
        their models); a refused connection, a timeout or the deadline will not.

        Raises:
            EngineUnavailable: naming the address and what to do.
        """
        import openai

        try:
            self._within_deadline(lambda client: client.models.list())
        except openai.APIStatusError:
            return
        except Exception as exc:  # whatever stood in the way, the message says it
            raise EngineUnavailable(
                f"the LLM server at {self.settings.base_url} cannot be used "
                f"({_describe(exc)}): start it or give --llm-base-url, or use "
                "--engine offline"
            ) from None

    def request(self, messages: Sequence[Message]) -> dict[str, Any]:
        """The request body for ``messages``: also the cache key."""
        s = self.settings
        body: dict[str, Any] = {
            "model": s.model,
            "messages": [{"role": m["role"], "content": m["content"]} for m in messages],
            "max_tokens": s.max_tokens,
            "temperature": s.temperature,
        }
        if s.seed is not None:
            body["seed"] = s.seed
        return body

    def complete(self, part: str, messages: Sequence[Message]) -> str:
        """The model's answer to ``messages`` (from the cache when it has it).

        Raises:
            EngineUnavailable: the server failed (after the client's retries) or the
                breaker is open.
        """
        self._asked[part] = list(messages)
        body = self.request(messages)
        key = ResponseCache.key(body) if self.cache is not None else ""
        if self.cache is not None and (hit := self.cache.get(key)) is not None:
            self.usage.cached += 1
            return str(hit["text"])
        if self._clock() < self._open_until:
            self.usage.failures += 1
            raise EngineUnavailable(f"{part}: the LLM server failed repeatedly; not calling it")
        start = time.perf_counter()
        try:
            response = self._create(body)
            text, tokens = _read_response(response)
        except Exception as exc:  # whatever a server sends (or fails to), never fatal
            self.usage.seconds += time.perf_counter() - start
            self.usage.failures += 1
            self._failed_in_a_row += 1
            if self._failed_in_a_row >= self.settings.breaker_after:
                self._open_until = self._clock() + self.settings.breaker_cooldown_s
            message = f"{part}: {_describe(exc)}"
            self.usage.note(message)
            raise EngineUnavailable(message) from None
        self.usage.seconds += time.perf_counter() - start
        self._failed_in_a_row = 0
        self.usage.calls += 1
        self.usage.tokens += tokens
        if self.cache is not None:
            try:
                self.cache.put(key, body, text, tokens)
            except OSError as exc:
                self.usage.note(f"cache: cannot write {self.cache.folder} ({exc.strerror})")
        return text

    def forget(self, messages: Sequence[Message]) -> None:
        """Evict the cached answer to ``messages``: what it said could not be used (a
        program that faulted), so a rerun asks the server again rather than replaying it."""
        if self.cache is not None:
            self.cache.evict(ResponseCache.key(self.request(messages)))

    def forget_last(self, part: str) -> None:
        """Evict the cached answer to ``part``'s latest question (see :meth:`forget`)."""
        messages = self._asked.pop(part, None)
        if messages is not None:
            self.forget(messages)

    def reset(self) -> None:
        """Start an episode: zero the usage. The breaker is left as it is: a server that
        failed in the last episode is not waited on again for each new one (episodes that
        fell back are marked as such in their summaries)."""
        self.usage.reset()

    @property
    def breaker_open(self) -> bool:
        """Whether the breaker is open now (the server is not being called)."""
        return self._clock() < self._open_until

    def summary(self) -> dict[str, object]:
        return self.usage.summary()

    def ask(
        self,
        part: str,
        messages: Sequence[Message],
        parse: Callable[[str], T],
        *,
        tries: int | None = None,
    ) -> T:
        """Ask until ``parse`` accepts an answer; each rejection is fed back with its reason.

        Raises:
            LanguageModelError: after ``tries`` invalid answers, or when the server fails.
        """
        attempts = tries if tries is not None else self.settings.tries
        conversation = list(messages)
        reason = ""
        for _ in range(attempts):
            text = self.complete(part, conversation)
            try:
                return parse(text)
            except (AnswerError, RecursionError) as exc:
                reason = str(exc)
                self.usage.invalid += 1
                self.usage.note(f"{part}: invalid answer ({reason})")
                conversation = [
                    *messages,
                    {"role": "assistant", "content": text[:4000]},
                    {"role": "user", "content": retry_message(reason)},
                ]
        raise LanguageModelError(f"{part}: no valid answer in {attempts} tries (last: {reason})")


class DeadlinePassed(Exception):
    """A request outlived its wall-clock deadline (internal: it becomes a failure)."""


def retry_message(reason: str) -> str:
    """What the model is told after an invalid answer."""
    return f"That answer cannot be used: {reason}. Answer again, in exactly the format asked for."


MAX_ANSWER = 32_000
"""Characters of an answer that are read; the rest is cut (no part needs more)."""


def _read_response(response: Any) -> tuple[str, int]:
    """The answer's text and token count, from whatever the server sent.

    Raises:
        MalformedResponse: when it is not a chat completion with a text message.
    """
    choices = getattr(response, "choices", None)
    if not isinstance(choices, list):
        raise MalformedResponse(f"no list of choices in the answer ({type(response).__name__})")
    if not choices:
        raise MalformedResponse("the answer has no choices")
    message = getattr(choices[0], "message", None)
    if message is None:
        raise MalformedResponse("the first choice has no message")
    content = getattr(message, "content", None)
    if isinstance(content, list):  # content parts: keep the text ones
        content = "".join(_part_text(p) for p in content)
    if content is None:
        content = ""
    if not isinstance(content, str):
        raise MalformedResponse(f"the message's content is a {type(content).__name__}")
    try:
        tokens = int(getattr(getattr(response, "usage", None), "total_tokens", 0) or 0)
    except (TypeError, ValueError):
        tokens = 0
    text = _THINKING.sub("", content[: 4 * MAX_ANSWER])[:MAX_ANSWER]
    # lone surrogates would break the next request's encoding: replace them
    return text.encode("utf-8", "replace").decode("utf-8"), max(tokens, 0)


def _part_text(part: Any) -> str:
    text = part.get("text") if isinstance(part, dict) else getattr(part, "text", None)
    return text if isinstance(text, str) else ""


def _describe(exc: Exception) -> str:
    status = getattr(exc, "status_code", None)
    if status is not None:
        return f"the server answered HTTP {status}"
    name = type(exc).__name__
    if isinstance(exc, MalformedResponse):
        return f"the server's answer is malformed: {exc}"
    if isinstance(exc, DeadlinePassed):
        return f"the server sent {exc}"
    if "Timeout" in name:
        return "the server did not answer within the timeout"
    if "Connection" in name:
        return f"cannot reach the server ({name})"
    return f"the request failed ({name}: {str(exc)[:200]})"


_THINKING = re.compile(r"<think>.*?(?:</think>|$)", re.DOTALL)
_FENCE = re.compile(r"```[a-zA-Z]*\s*\n(.*?)```", re.DOTALL)


def extract_json(text: str) -> Any:
    """The first JSON object in ``text``, inside a code fence or prose.

    Raises:
        AnswerError: when there is none.
    """
    if not text.strip():
        raise AnswerError("the answer was empty")
    candidates = [m.group(1) for m in _FENCE.finditer(text)] + [text]
    decoder = json.JSONDecoder()
    for candidate in candidates:
        start = candidate.find("{")
        while start != -1:
            try:
                value, _ = decoder.raw_decode(candidate, start)
            except RecursionError:
                raise AnswerError("the answer's JSON is nested too deeply") from None
            except ValueError:
                start = candidate.find("{", start + 1)
                continue
            if isinstance(value, dict):
                return value
            start = candidate.find("{", start + 1)
    raise AnswerError("the answer holds no JSON object")
