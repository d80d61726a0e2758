"""The browser demo's HTTP API and page: a FastAPI app over a :class:`SessionStore`."""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Annotated, Any

from fastapi import FastAPI, Request, Response
from fastapi import Path as PathParam
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict, Field, field_validator

from micobot.errors import (
    MicobotError,
    NotYourTurn,
    RobotLinkError,
    SessionsFull,
    UnknownSession,
)
from micobot.taskfile import builtin_tasks, load_task
from micobot.web.limits import guard
from micobot.web.sessions import MAX_CHARS, Session, SessionSettings, SessionStore

_STATIC = Path(__file__).with_name("static")
SessionId = Annotated[str, PathParam(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_-]+$")]


class NewSession(BaseModel):
    """``POST /api/sessions``: which built-in task to play, and the robot's luck."""

    model_config = ConfigDict(extra="forbid")

    task: str = Field(default="pour_package", min_length=1, max_length=64)
    seed: int = Field(default=0, ge=0, le=2**31 - 1)

    @field_validator("task")
    @classmethod
    def _builtin(cls, name: str) -> str:
        names = builtin_tasks()
        if name not in names:  # never a path: the server reads no file a visitor names
            raise ValueError(f"unknown task {name!r}: choose one of {', '.join(names)}")
        return name


class Line(BaseModel):
    """``POST /api/sessions/{id}/say``: what the person says; empty text is silence."""

    model_config = ConfigDict(extra="forbid")

    text: str = Field(default="", max_length=MAX_CHARS)

    @field_validator("text")
    @classmethod
    def _encodable(cls, text: str) -> str:
        try:  # a lone surrogate (JSON "\ud800") is a str that no log or page can hold
            text.encode("utf-8")
        except UnicodeEncodeError:
            raise ValueError("the text holds a character that is not Unicode text") from None
        return text


class Confirmation(BaseModel):
    """``POST /api/sessions/{id}/confirm``: let the pending physical action run, or block it."""

    model_config = ConfigDict(extra="forbid")

    allow: bool


def create_app(
    settings: SessionSettings | None = None, store: SessionStore | None = None
) -> FastAPI:
    """The demo's app: the page at ``/``, its files under ``/static``, the API under ``/api``.

    Args:
        settings: How sessions run (defaults when omitted).
        store: The session store (one is made from ``settings`` when omitted; a test
            passes its own, e.g. with a fake clock); its settings then win over ``settings``.
    """
    if store is None:  # not `store or ...`: an empty store is falsy (it has a length)
        store = SessionStore(settings or SessionSettings())
    settings, sessions = store.settings, store
    tasks = _task_listing()

    @contextlib.asynccontextmanager
    async def lifespan(_: FastAPI) -> AsyncIterator[None]:
        sweeper = asyncio.create_task(_sweep_every(sessions, min(30.0, settings.ttl_s / 4)))
        try:
            yield
        finally:
            sweeper.cancel()
            await run_in_threadpool(sessions.close_all)

    app = FastAPI(
        title="micobot",
        summary="Share a household task with the robot by talking it over.",
        lifespan=lifespan,
    )
    app.state.sessions = sessions
    guard(app)

    @app.exception_handler(MicobotError)
    async def _micobot_error(request: Request, exc: MicobotError) -> JSONResponse:
        status, headers = 400, {}  # e.g. a --qr model that does not fit the chosen task
        if isinstance(exc, UnknownSession):
            status = 404
        elif isinstance(exc, SessionsFull):
            status, headers = 503, {"Retry-After": "60"}
        elif isinstance(exc, NotYourTurn):
            status = 409
        elif isinstance(exc, RobotLinkError):
            status = 502  # the robot's driver, behind this server, is not there
        return JSONResponse({"detail": str(exc)}, status_code=status, headers=headers)

    @app.get("/", include_in_schema=False)
    def index() -> FileResponse:
        return FileResponse(_STATIC / "index.html")

    @app.get("/api/tasks")
    def list_tasks() -> list[dict[str, Any]]:
        """The built-in tasks (as ``micobot tasks`` lists them)."""
        return tasks

    @app.get("/api/limits")
    def limits() -> dict[str, Any]:
        """What the server allows: line length, sessions, TTL, whether actions need confirming."""
        return {
            "max_chars": MAX_CHARS,
            "max_sessions": settings.max_sessions,
            "session_ttl_s": settings.ttl_s,
            "confirm_physical": settings.confirm_physical,
        }

    @app.post("/api/sessions", status_code=201)
    def create_session(body: NewSession | None = None) -> dict[str, Any]:
        """Start an episode; the answer is its first state (the robot has made its move)."""
        body = body or NewSession()
        return sessions.create(load_task(body.task), body.seed).snapshot()

    @app.get("/api/sessions/{session_id}")
    def get_session(session_id: SessionId) -> dict[str, Any]:
        """The session's state now (poll it while ``phase`` is ``robot``)."""
        return sessions.get(session_id).snapshot()

    @app.post("/api/sessions/{session_id}/say")
    def say(session_id: SessionId, body: Line) -> dict[str, Any]:
        """Say a line (empty: stay silent); the answer is the state after the robot's move."""
        session: Session = sessions.get(session_id)
        session.say(body.text)
        return session.snapshot()

    @app.post("/api/sessions/{session_id}/confirm")
    def confirm(session_id: SessionId, body: Confirmation) -> dict[str, Any]:
        """Confirm or block the robot's pending physical action (``--confirm-physical``)."""
        session = sessions.get(session_id)
        session.confirm(body.allow)
        return session.snapshot()

    @app.post("/api/sessions/{session_id}/cancel")
    def cancel(session_id: SessionId) -> dict[str, Any]:
        """Stop the robot's physical step in flight (``serve --robot``; docs/robot.md)."""
        session = sessions.get(session_id)
        session.cancel()
        return session.snapshot()

    @app.delete("/api/sessions/{session_id}", status_code=204)
    def end_session(session_id: SessionId) -> Response:
        """End the episode and forget the session."""
        sessions.end(session_id)
        return Response(status_code=204)

    @app.get("/api/sessions/{session_id}/frame.png")
    def frame(session_id: SessionId) -> Response:
        """The latest picture of the apartment (add ``?v=`` the state's ``frame_version``)."""
        png, version = sessions.get(session_id).frame_png()
        return Response(png, media_type="image/png", headers={"ETag": f'"{version}"'})

    app.mount("/static", StaticFiles(directory=_STATIC), name="static")
    return app


def _task_listing() -> list[dict[str, Any]]:
    listing = []
    for name in builtin_tasks():
        task = load_task(name)
        listing.append(
            {
                "name": name,
                "title": task.title,
                "description": task.description,
                "abstract_steps": len(task.plan),
                "steps": len(task.steps),
            }
        )
    return listing


async def _sweep_every(sessions: SessionStore, seconds: float) -> None:
    while True:
        await asyncio.sleep(seconds)
        await run_in_threadpool(sessions.sweep)
