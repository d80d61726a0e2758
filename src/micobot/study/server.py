"""The study server: the participant's pages and the experimenter's, over a :class:`Study`.

Participants open ``/p/{code}`` (the link the experimenter hands out); every participant
route is keyed by that code and answers only with that participant's own state, which never
names a condition. The experimenter's page (``/experimenter``) and its API need the secret
(``MICOBOT_STUDY_SECRET``) as a bearer token; there is no default, and a request without it
gets 401.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Annotated, Any

from fastapi import Depends, FastAPI, Header, HTTPException, Request, Response
from fastapi import Path as PathParam
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict, Field

from micobot.errors import MicobotError, NotYourTurn, StudyError, UnknownParticipant, WrongStage
from micobot.study.service import Study
from micobot.web.limits import guard
from micobot.web.sessions import MAX_CHARS

_STATIC = Path(__file__).with_name("static")
SECRET_ENV = "MICOBOT_STUDY_SECRET"
MIN_SECRET = 12
Code = Annotated[str, PathParam(min_length=8, max_length=64, pattern=r"^[A-Za-z0-9_-]+$")]


class _Body(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Consent(_Body):
    agree: bool


class Start(_Body):
    position: int = Field(ge=1, le=30)


class Line(_Body):
    text: str = Field(default="", max_length=MAX_CHARS)


class Answers(_Body):
    position: int = Field(ge=1, le=30)
    answers: dict[str, Annotated[int, Field(ge=1, le=5)]]


class Preference(_Body):
    choice: str = Field(pattern=r"^(first|second)$")


class Gate(_Body):
    trial: int = Field(ge=1)
    allow: bool


def check_secret(secret: str | None) -> str:
    """The experimenter's secret, checked.

    Raises:
        StudyError: when it is missing or shorter than 12 characters.
    """
    if not secret or len(secret) < MIN_SECRET:
        raise StudyError(
            f"set {SECRET_ENV} to a secret of at least {MIN_SECRET} characters for the "
            "experimenter's page (there is no default): e.g. "
            f"export {SECRET_ENV}=$(python -c 'import secrets; print(secrets.token_urlsafe(18))')"
        )
    return secret


def create_study_app(study: Study, secret: str) -> FastAPI:
    """The study's app (see the module docstring).

    Raises:
        StudyError: for a missing or short secret.
    """
    expected = check_secret(secret).encode("utf-8")

    @contextlib.asynccontextmanager
    async def lifespan(_: FastAPI) -> AsyncIterator[None]:
        sweeper = asyncio.create_task(_sweep_every(study, min(30.0, study.settings.ttl_s / 4)))
        try:
            yield
        finally:
            sweeper.cancel()
            await run_in_threadpool(study.close)

    app = FastAPI(title="micobot study", lifespan=lifespan, docs_url=None, redoc_url=None)
    app.state.study = study
    guard(app)

    @app.exception_handler(MicobotError)
    async def _micobot_error(request: Request, exc: MicobotError) -> JSONResponse:
        status = 400
        if isinstance(exc, UnknownParticipant):
            status = 404
        elif isinstance(exc, WrongStage | NotYourTurn):
            status = 409
        return JSONResponse({"detail": str(exc)}, status_code=status)

    def experimenter(authorization: Annotated[str | None, Header()] = None) -> None:
        given = (authorization or "").removeprefix("Bearer ").encode("utf-8")
        if not hmac.compare_digest(given, expected):
            raise HTTPException(
                401, "the experimenter's secret is missing or wrong", {"WWW-Authenticate": "Bearer"}
            )

    secured = [Depends(experimenter)]

    @app.get("/p/{code}", include_in_schema=False)
    def participant_page(code: Code) -> FileResponse:
        return FileResponse(_STATIC / "participant.html")

    @app.get("/experimenter", include_in_schema=False)
    def experimenter_page() -> FileResponse:  # the page is public; its data needs the secret
        return FileResponse(_STATIC / "experimenter.html")

    @app.get("/api/p/{code}")
    def state(code: Code) -> dict[str, Any]:
        return study.state(code)

    @app.post("/api/p/{code}/consent")
    def consent(code: Code, body: Consent) -> dict[str, Any]:
        return study.consent(code, body.agree)

    @app.post("/api/p/{code}/start")
    def start(code: Code, body: Start) -> dict[str, Any]:
        study.begin_trial(code, body.position)
        return study.state(code)

    @app.post("/api/p/{code}/say")
    def say(code: Code, body: Line) -> dict[str, Any]:
        return study.say(code, body.text)

    @app.get("/api/p/{code}/frame.png")
    def frame(code: Code) -> Response:
        return Response(study.frame(code), media_type="image/png")

    @app.post("/api/p/{code}/answers")
    def answers(code: Code, body: Answers) -> dict[str, Any]:
        return study.answer(code, body.position, body.answers)

    @app.post("/api/p/{code}/preference")
    def preference(code: Code, body: Preference) -> dict[str, Any]:
        return study.prefer(code, body.choice)

    @app.get("/api/experimenter/overview", dependencies=secured)
    def overview() -> dict[str, Any]:
        return study.overview()

    @app.post("/api/experimenter/participants", status_code=201, dependencies=secured)
    def enroll() -> dict[str, Any]:
        p = study.enroll()
        return {"number": p.number, "code": p.code, "link": f"/p/{p.code}"}

    @app.post("/api/experimenter/gate", dependencies=secured)
    def gate(body: Gate) -> dict[str, Any]:
        return study.gate(body.trial, body.allow)

    app.mount("/static", StaticFiles(directory=_STATIC), name="static")
    return app


async def _sweep_every(study: Study, seconds: float) -> None:
    while True:
        await asyncio.sleep(seconds)
        await run_in_threadpool(study.sweep)
