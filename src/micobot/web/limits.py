"""What the demo's and the study's APIs take from a request: at most :data:`MAX_BODY_BYTES`
of body, and errors that never echo the input; and the headers every answer carries.
:func:`guard` puts all of it on an app.

FastAPI's default answer to an invalid body repeats the input; a body holding NaN,
Infinity, ``1e400`` or a lone surrogate then cannot be encoded as JSON, and the visitor
got a 500, while a 100 MB body came back whole. Here a body over the limit is refused
with 413 before it is read to its end (``Content-Length`` or, without one, as it
arrives), and a validation error says where and what, cut short, and nothing more.

The limit is an ASGI middleware of its own rather than the framework's: the oldest
FastAPI the project supports (0.110) has no body limit.
"""

from __future__ import annotations

import json
from collections.abc import Awaitable, Callable
from typing import Any

from fastapi import FastAPI, Request, Response
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

__all__ = ["MAX_BODY_BYTES", "SECURITY_HEADERS", "BodyLimit", "guard", "validation_error"]

MAX_BODY_BYTES = 64 * 1024
"""The largest request body taken (a line of dialog is at most a few hundred bytes)."""
_MESSAGE_CHARS = 200
SECURITY_HEADERS = {
    # The pages load nothing from elsewhere and nothing runs inline.
    "Content-Security-Policy": "default-src 'self'; img-src 'self'; object-src 'none'; "
    "base-uri 'none'; frame-ancestors 'none'; form-action 'none'",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "Cache-Control": "no-store",
}


def guard(app: FastAPI) -> None:
    """The body limit, errors that never echo the input, and :data:`SECURITY_HEADERS` on
    every answer of ``app``."""
    app.add_middleware(BodyLimit)
    app.add_exception_handler(RequestValidationError, validation_error)

    @app.middleware("http")
    async def _security_headers(
        request: Request, call_next: Callable[[Request], Awaitable[Response]]
    ) -> Response:
        response = await call_next(request)
        for key, value in SECURITY_HEADERS.items():
            response.headers.setdefault(key, value)
        return response


class BodyLimit:
    """Refuse request bodies over ``limit`` bytes with 413."""

    def __init__(self, app: ASGIApp, limit: int = MAX_BODY_BYTES) -> None:
        self.app, self.limit = app, limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = dict(scope["headers"]).get(b"content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > self.limit):
            await _too_large(self.limit)(scope, receive, send)
            return
        received = 0

        async def limited() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.limit:  # FastAPI passes an HTTPException through
                    raise HTTPException(413, _too_large_text(self.limit))
            return message

        await self.app(scope, limited, send)


def _too_large_text(limit: int) -> str:
    return f"the request body is larger than {limit} bytes"


def _too_large(limit: int) -> JSONResponse:
    return JSONResponse({"detail": _too_large_text(limit)}, status_code=413)


async def validation_error(request: Request, exc: Exception) -> JSONResponse:
    """422 naming each bad field and why, without the input (which may not even be JSON)."""
    errors = exc.errors() if isinstance(exc, RequestValidationError) else []
    detail = [
        {
            "loc": [_plain(part) for part in error.get("loc", ())][:8],
            "msg": _plain(error.get("msg", "invalid"))[:_MESSAGE_CHARS],
            "type": _plain(error.get("type", "invalid"))[:64],
        }
        for error in errors[:10]
    ]
    json.dumps(detail, allow_nan=False)  # what is left is always encodable
    return JSONResponse({"detail": detail}, status_code=422)


def _plain(value: Any) -> Any:
    if isinstance(value, int) and not isinstance(value, bool):
        return value if abs(value) < 2**53 else str(value.bit_length()) + "-bit number"
    text = value if isinstance(value, str) else type(value).__name__
    return text.encode("utf-8", "replace").decode("utf-8")[:_MESSAGE_CHARS]
