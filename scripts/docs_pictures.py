"""Make the docs' pictures: the browser demo at start, mid-game and end, and three GIF frames.

    PYTHONPATH=src python scripts/docs_pictures.py          # writes docs/pictures/*.png

It plays one episode of `pour_package` in the page (Chromium via Playwright, against a
uvicorn server on a free port of 127.0.0.1: silent until the robot asks, then refusing
once and agreeing after) and one episode of
`micobot run --seed 2 --render` (the same episode the docs' transcript shows); it needs
the web extra, playwright and /usr/bin/chromium. Nothing is fetched from elsewhere.
"""

from __future__ import annotations

import socket
import sys
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "pictures"
CHROMIUM = "/usr/bin/chromium"


@contextmanager
def demo_server(log_dir: Path) -> Iterator[str]:
    """`micobot serve` in a thread on a free port; yields its base URL."""
    import uvicorn

    from micobot.web import SessionSettings, create_app

    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    server = uvicorn.Server(
        uvicorn.Config(create_app(SessionSettings(log_dir=log_dir)), log_level="warning")
    )
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    for _ in range(200):
        if server.started:
            break
        threading.Event().wait(0.05)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(timeout=15)
        sock.close()


def page_screenshots(out: Path) -> list[Path]:
    from playwright.sync_api import expect, sync_playwright

    shots = []
    with (
        tempfile.TemporaryDirectory() as logs,
        demo_server(Path(logs)) as url,
        sync_playwright() as p,
    ):
        browser = p.chromium.launch(
            executable_path=CHROMIUM,
            args=["--no-sandbox", "--disable-gpu", "--disable-background-networking"],
        )
        page = browser.new_page(viewport={"width": 1400, "height": 950})
        page.goto(url + "/")
        page.select_option("[data-testid=task]", "pour_package")
        page.click("[data-testid=start]")
        expect(page.locator("[data-testid=status]")).to_contain_text("Your turn", timeout=15_000)
        shots.append(out / "web-start.png")
        page.screenshot(path=shots[-1], full_page=True)
        line = page.locator("[data-testid=line]")
        refused = False
        for _ in range(20):
            if page.locator("[data-testid=summary]").is_visible():
                break
            said = page.locator("[data-testid=chat] li.robot.say")
            asked = said.count() > 0 and "?" in said.last.inner_text()
            answer = "" if not asked else "yes, I will do it" if refused else "no, I'm busy"
            if asked and not refused:
                refused = True
            line.fill(answer)
            line.press("Enter")
            page.wait_for_function(
                "() => !document.getElementById('line').disabled"
                " || !document.getElementById('summary').hidden",
                timeout=15_000,
            )
            if answer.startswith("no") and not any("mid" in s.name for s in shots):
                shots.append(out / "web-mid.png")
                page.screenshot(path=shots[-1], full_page=True)
        expect(page.locator("[data-testid=summary]")).to_be_visible(timeout=15_000)
        shots.append(out / "web-end.png")
        page.screenshot(path=shots[-1], full_page=True)
        browser.close()
    return shots


def gif_frames(out: Path) -> list[Path]:
    """Three frames (first, middle, last) of `micobot run --seed 2 --render episode.gif`."""
    from PIL import Image

    from micobot.cli import app

    gif = out / "episode.gif"
    with suppress(SystemExit):
        app(["run", "--seed", "2", "--render", str(gif)], standalone_mode=False)
    image = Image.open(gif)
    picks = {"first": 0, "mid": image.n_frames // 2, "last": image.n_frames - 1}
    frames = []
    for name, i in picks.items():
        image.seek(i)
        frames.append(out / f"episode-{name}.png")
        image.convert("RGB").save(frames[-1])
    return frames


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    made = [*gif_frames(OUT), *page_screenshots(OUT)]
    for path in made:
        print(path.relative_to(ROOT))


if __name__ == "__main__":
    sys.exit(main())
