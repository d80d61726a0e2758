"""Two whole participants in Debian's Chromium, and an experimenter gating the robot live."""

from __future__ import annotations

import json
import socket
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

pytest.importorskip("fastapi", reason="the web extra is not installed")
uvicorn = pytest.importorskip("uvicorn", reason="the web extra is not installed")
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")

from micobot.study.analysis import analyze  # noqa: E402
from micobot.study.server import create_study_app  # noqa: E402
from micobot.study.service import Study  # noqa: E402

CHROMIUM = Path("/usr/bin/chromium")
SECRET = "browser-test-secret"
pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(), reason=f"{CHROMIUM} is missing: apt-get install -y chromium"
)
LINES = ("Sure, I can do that.", "Yes, I'll do it.", "ok")


@pytest.fixture
def server(study: Study) -> Iterator[str]:
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    server = uvicorn.Server(uvicorn.Config(create_study_app(study, SECRET), log_level="warning"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    for _ in range(200):
        if server.started:
            break
        threading.Event().wait(0.05)
    assert server.started
    yield f"http://127.0.0.1:{port}"
    server.should_exit = True
    thread.join(timeout=15)
    sock.close()


def _play_trial(page, operator, gated: list[int]) -> None:
    said = 0
    for _ in range(400):
        stage = page.locator("#app").get_attribute("data-stage")
        if stage != "trial":
            return
        if page.locator("#waiting").count():
            button = operator.locator("#gates .approve").first
            if button.count():
                if not gated:  # the page polls every second; a waiting gate's button stays
                    # the same element, so that a click cannot land on one being replaced
                    handle = button.element_handle()
                    operator.wait_for_timeout(2500)
                    assert handle.evaluate("b => b.isConnected")
                button.click()
                gated.append(1)
                page.wait_for_timeout(300)
                continue
        if page.locator("#line").count() and page.locator("#say").is_enabled():
            page.fill("#line", LINES[said % len(LINES)])
            page.click("#say")
            said += 1
            page.wait_for_function(
                "() => !document.querySelector('#line')"
                " || document.querySelector('#line').value === ''"
            )
        page.wait_for_timeout(150)
    raise AssertionError("the trial did not end")


def test_two_participants_and_an_experimenter_in_chromium(server: str, study: Study):
    outside: list[str] = []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=str(CHROMIUM),
            args=["--no-sandbox", "--disable-gpu", "--disable-background-networking"],
        )
        try:
            operator = browser.new_context().new_page()
            operator.goto(f"{server}/experimenter")
            operator.fill("#secret", "not-the-secret-at-all")
            operator.click("#signin")
            operator.wait_for_selector("#error:not([hidden])")
            assert operator.locator("#panel").is_hidden()
            operator.fill("#secret", SECRET)
            operator.click("#signin")
            operator.wait_for_selector("#panel:not([hidden])")
            ratings = [(4, 3, 5, 2), (1, 2, 3, 4), (5, 5, 4, 4), (2, 1, 1, 3)]
            choices = ("first", "second")
            codes: list[str] = []
            gated: list[int] = []
            for k in range(2):
                operator.click("#enroll")
                operator.wait_for_function(
                    "() => document.querySelector('#new-link').textContent"
                    f".startsWith('participant {k}:')"
                )
                link = operator.locator("#participant-link")
                url = link.get_attribute("href")
                assert url is not None
                codes.append(url.rsplit("/", 1)[1])
                context = browser.new_context()
                page = context.new_page()
                page.on(
                    "request", lambda r: None if r.url.startswith(server) else outside.append(r.url)
                )
                page.goto(url)
                page.click("#agree")
                for position in (1, 2):
                    page.wait_for_selector("#start")
                    page.click("#start")
                    page.wait_for_selector("#app[data-stage=trial]")
                    if position == 1 and k == 0:
                        page.reload()  # a reload resumes the trial
                        page.wait_for_selector("#app[data-stage=trial]")
                    _play_trial(page, operator, gated)
                    page.wait_for_selector("#submit-answers")
                    body = page.content()
                    for name in ("alpha", "beta", "micobot", "hierarchy"):
                        assert name not in body
                    for item, value in zip(
                        ("satisfaction", "communication", "help_amount", "limitations"),
                        ratings[2 * k + position - 1],
                        strict=True,
                    ):
                        page.check(f"#{item}-{value}")
                    page.click("#submit-answers")
                page.click(f"#prefer-{choices[k]}")
                page.wait_for_selector("#completion-code")
                assert len(page.locator("#completion-code").inner_text()) == 8
                context.close()
            assert gated, "the experimenter approved physical actions"
            operator.wait_for_function(  # the page polls: the last answer shows within seconds
                "() => [...document.querySelectorAll('#participants .status')]"
                ".map((c) => c.textContent).join() === 'complete,complete'"
            )
            assert operator.locator("#participants .status").all_inner_texts() == [
                "complete",
                "complete",
            ]
        finally:
            browser.close()
    assert outside == []
    people = {p.code: p for p in study.store.participants()}
    got: dict[tuple[int, int, str], int | str | None] = {}
    for a in study.store.answers():
        number = next(p.number for p in people.values() if p.id == a.participant_id)
        got[(number, a.position, a.item)] = a.value if a.item != "preference" else a.choice
    expected: dict[tuple[int, int, str], int | str] = {}
    for k in range(2):
        for position in (1, 2):
            for item, value in zip(
                ("satisfaction", "communication", "help_amount", "limitations"),
                ratings[2 * k + position - 1],
                strict=True,
            ):
                expected[(k, position, item)] = value
        expected[(k, 0, "preference")] = choices[k]
    assert got == expected
    assert {t.status for t in study.store.trials()} == {"complete"}
    assert len(study.store.trials()) == 4
    gates = [i for t in study.store.trials() for i in study.store.inputs(t.id) if i.kind == "gate"]
    assert len(gates) == len(gated)
    report = analyze(study.store)
    assert report["participants"]["complete"] == 2
    sat = {n: c["likert"]["satisfaction"]["mean"] for n, c in report["conditions"].items()}
    by_condition: dict[str, list[int]] = {}
    for k, code in enumerate(codes):
        order = people[code].order
        for position in (1, 2):
            by_condition.setdefault(order[position - 1], []).append(
                ratings[2 * k + position - 1][0]
            )
    assert sat == {n: sum(v) / len(v) for n, v in by_condition.items()}
    json.dumps(report)
