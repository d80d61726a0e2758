"""The page in a real browser: Playwright drives Debian's Chromium against a live server."""

from __future__ import annotations

import shutil
import socket
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

pytest.importorskip("fastapi", reason="the web extra is not installed: pip install -e '.[web]'")
uvicorn = pytest.importorskip("uvicorn", reason="the web extra is not installed")
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")

from micobot.web import SessionSettings, create_app  # noqa: E402

CHROMIUM = Path("/usr/bin/chromium")
ARTIFACTS = Path(__file__).resolve().parents[2] / "out"  # gitignored

pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(), reason=f"{CHROMIUM} is missing: apt-get install -y chromium"
)


@pytest.fixture
def server(tmp_path: Path) -> Iterator[str]:
    """A uvicorn server on a free port of 127.0.0.1, in a thread; yields its base URL."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    app = create_app(SessionSettings(log_dir=tmp_path / "logs"))
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    for _ in range(200):
        if server.started:
            break
        threading.Event().wait(0.05)
    assert server.started, "the server did not start"
    yield f"http://127.0.0.1:{port}"
    server.should_exit = True
    thread.join(timeout=15)
    sock.close()


def test_a_short_episode_in_chromium(server: str, tmp_path: Path):
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=str(CHROMIUM),
            args=["--no-sandbox", "--disable-gpu", "--disable-background-networking"],
        )
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            elsewhere: list[str] = []
            page.on(
                "request",
                lambda r: None if r.url.startswith(server) else elsewhere.append(r.url),
            )
            errors: list[str] = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(server + "/")
            page.select_option("[data-testid=task]", "pour_package")
            page.click("[data-testid=start]")
            status = page.locator("[data-testid=status]")
            sync_api.expect(status).to_contain_text("Your turn", timeout=15_000)
            frame = page.locator("[data-testid=frame]")
            first_src = frame.get_attribute("src")
            assert first_src
            assert page.locator("[data-testid=plan] .step").count() == 5
            line = page.locator("[data-testid=line]")
            chat = page.locator("[data-testid=chat]")
            for _ in range(12):
                if page.locator("[data-testid=summary]").is_visible():
                    break
                line.fill("yes")
                line.press("Enter")
                page.wait_for_function(
                    "() => !document.getElementById('line').disabled"
                    " || !document.getElementById('summary').hidden",
                    timeout=15_000,
                )
            sync_api.expect(page.locator("[data-testid=summary]")).to_contain_text("Success")
            assert frame.get_attribute("src") != first_src
            page.wait_for_function(  # the picture really loads
                "() => { const i = document.getElementById('frame');"
                " return i.complete && i.naturalWidth > 0; }",
                timeout=5_000,
            )
            sync_api.expect(chat).to_contain_text("you: yes")
            sync_api.expect(chat.locator("li.robot").first).to_be_visible()
            yours = page.locator("[data-testid=plan] .step.done.agent-H")
            assert yours.count() == 1  # the cut, the one step the robot cannot do
            sync_api.expect(yours.first).to_contain_text("done by you")
            robots = page.locator("[data-testid=plan] .step.done.agent-R")
            assert robots.count() == 4
            points = int(page.locator("[data-testid=phelp]").get_attribute("data-points") or 0)
            assert points >= 3
            mic = page.locator("[data-testid=mic]")
            if page.evaluate("!(window.SpeechRecognition || window.webkitSpeechRecognition)"):
                assert mic.is_disabled()
                assert "Web Speech API" in (mic.get_attribute("title") or "")
            shot = tmp_path / "web-demo.png"
            page.screenshot(path=str(shot), full_page=True)
            ARTIFACTS.mkdir(exist_ok=True)
            shutil.copy(shot, ARTIFACTS / "web-demo.png")
            assert not elsewhere, f"the page fetched from elsewhere: {elsewhere}"
            assert not errors, errors

            page.click("[data-testid=reset]")
            sync_api.expect(status).to_contain_text("Your turn", timeout=15_000)
            sync_api.expect(page.locator("[data-testid=summary]")).to_be_hidden()
            assert page.locator("[data-testid=plan] .step.done.agent-H").count() == 0
        finally:
            browser.close()


def test_the_page_explains_itself_legend_labels_and_plain_plan(server: str):
    """Before start a placeholder, not a broken image; after it, a legend of every marker,
    the plan in words with the code in a tooltip, a p_H plot with a tick per turn and marks
    for answers, the ending in words, and a favicon."""
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=str(CHROMIUM),
            args=["--no-sandbox", "--disable-gpu", "--disable-background-networking"],
        )
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            page.goto(server + "/")
            sync_api.expect(page.locator("[data-testid=frame-placeholder]")).to_be_visible()
            sync_api.expect(page.locator("[data-testid=frame]")).to_be_hidden()
            icon = page.locator("link[rel=icon]").get_attribute("href")
            assert icon
            assert page.request.get(server + icon).ok
            page.select_option("[data-testid=task]", "pour_package")
            page.click("[data-testid=start]")
            status = page.locator("[data-testid=status]")
            sync_api.expect(status).to_contain_text("Your turn", timeout=15_000)
            sync_api.expect(page.locator("[data-testid=frame-placeholder]")).to_be_hidden()
            legend = page.locator("[data-testid=legend]")
            for words in ("the robot", "you", "bowl", "package", "scissors", "kitchen counter"):
                sync_api.expect(legend).to_contain_text(words)
            assert legend.locator("li.object").count() == 3
            alt = page.locator("[data-testid=frame]").get_attribute("alt") or ""
            assert "green square" in alt
            assert "legend" in alt
            first = page.locator("[data-testid=plan] .step .primitive").first
            sync_api.expect(first).to_have_text("1. bring the bowl to the coffee table")
            assert first.get_attribute("title") == "pickplace(bowl, coffee_table)"
            plan_text = page.locator("[data-testid=plan]").inner_text()
            assert "pickplace(" not in plan_text
            assert "_" not in plan_text
            line = page.locator("[data-testid=line]")
            for _ in range(20):  # silent until asked, then refuse every time
                if page.locator("[data-testid=summary]").is_visible():
                    break
                said = page.locator("[data-testid=chat] li.robot.say")
                asked = said.count() > 0 and "?" in said.last.inner_text()
                line.fill("no, I won't" if asked else "")
                line.press("Enter")
                page.wait_for_function(
                    "() => !document.getElementById('line').disabled"
                    " || !document.getElementById('summary').hidden",
                    timeout=15_000,
                )
            summary = page.locator("[data-testid=summary]")
            sync_api.expect(summary).to_contain_text("the person twice refused a step")
            assert "human_refused_twice" not in summary.inner_text()
            assert ".jsonl" not in summary.inner_text()
            canvas = page.locator("[data-testid=phelp]")
            ticks = int(canvas.get_attribute("data-ticks") or 0)
            points = int(canvas.get_attribute("data-points") or 0)
            assert ticks >= min(points, 12) > 2  # a tick per turn, not only the first and last
            assert int(canvas.get_attribute("data-refused") or 0) >= 2
            assert int(canvas.get_attribute("data-accepted") or 0) == 0
        finally:
            browser.close()
