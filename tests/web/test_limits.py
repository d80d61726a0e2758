"""Hostile request bodies: non-finite numbers, unencodable strings, huge bodies, threads."""

from __future__ import annotations

import threading

import pytest

pytest.importorskip("fastapi", reason="the web extra is not installed: pip install -e '.[web]'")

from micobot.program.allowlist import check_program
from micobot.web.limits import MAX_BODY_BYTES
from tests.web.test_api import start

RAW = {"content-type": "application/json"}


@pytest.mark.parametrize(
    "body",
    [
        b'{"task": "pour_package", "seed": NaN}',
        b'{"task": "pour_package", "seed": Infinity}',
        b'{"task": "pour_package", "seed": -Infinity}',
        b'{"task": "pour_package", "seed": 1e400}',
        b'{"task": "\\ud800"}',
        b'{"task": "pour_package", "seed": 0, "extra": NaN}',
    ],
)
def test_non_finite_numbers_and_lone_surrogates_are_422_not_500(client, body):
    response = client.post("/api/sessions", content=body, headers=RAW)
    assert response.status_code == 422, response.text
    detail = response.json()["detail"]
    assert detail
    assert all({"loc", "msg", "type"} == set(d) for d in detail)  # no "input" echoed


@pytest.mark.parametrize("text", [b'"\\ud800"', b'"ok \\udfff"', b"NaN", b"1e400"])
def test_a_line_that_is_not_unicode_text_is_422_and_never_reaches_the_episode(client, text):
    state = start(client)
    sid = state["session"]
    response = client.post(
        f"/api/sessions/{sid}/say", content=b'{"text": ' + text + b"}", headers=RAW
    )
    assert response.status_code == 422, response.text
    after = client.get(f"/api/sessions/{sid}").json()
    assert after["turn"] == state["turn"]


def test_a_body_over_64_kb_is_413_and_is_not_echoed(client):
    sid = start(client)["session"]
    big = b'{"text": "' + b"x" * (MAX_BODY_BYTES + 10) + b'"}'
    response = client.post(f"/api/sessions/{sid}/say", content=big, headers=RAW)
    assert response.status_code == 413
    assert len(response.content) < 200

    def chunks():  # no Content-Length: the limit counts what arrives
        yield b'{"text": "'
        for _ in range(40):
            yield b"y" * 4096
        yield b'"}'

    streamed = client.post(f"/api/sessions/{sid}/say", content=chunks(), headers=RAW)
    assert streamed.status_code == 413
    assert len(streamed.content) < 200


def test_a_422_does_not_echo_a_large_input(client):
    sid = start(client)["session"]
    response = client.post(f"/api/sessions/{sid}/say", json={"text": "z" * 60_000})
    assert response.status_code == 422
    assert len(response.content) < 1000
    assert "at most 500 characters" in response.text


def test_programs_parse_safely_from_many_threads():
    source = "\n".join(f"if next_step == {i}:\n    assign({i % 5 + 1}, 'H')" for i in range(40))
    errors: list[BaseException] = []

    def work() -> None:
        try:
            for _ in range(150):
                check_program(source, ["assign"], inputs=["next_step"])
        except BaseException as exc:
            errors.append(exc)

    threads = [threading.Thread(target=work) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert errors == []
