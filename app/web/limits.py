"""Request bodies are capped per route and refused with 413 before they are parsed.

Without a cap an anonymous 50 MB JSON body was parsed on the event loop (1.5 GB peak, the 2 Hz
ticks stalled 1.2 s). This is pure ASGI, not `BaseHTTPMiddleware`, so nothing is buffered here:
a declared `Content-Length` over the limit is refused before one byte is read, and a chunked
body is counted as it streams and cut off at the first chunk past the limit.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass

from fastapi import HTTPException, status
from starlette.types import ASGIApp, Message, Receive, Scope, Send

KIB = 1024

# The largest reading a device can send (app/sensors/readings.py): a heart rate with its 16 R-R
# intervals. A float is at most 24 characters in JSON ("-1.2345678901234567e-308"), an ISO time
# at most 32; key names and punctuation make up the rest. Worked out by `largest_reading()`
# below and pinned by a test: about 600 bytes, so 2 KiB leaves room for pretty-printing.
READINGS_PER_REQUEST = 1  # POST /api/sessions/{id}/readings takes one reading, not a batch
READING_BYTES = 2 * KIB


@dataclass(frozen=True)
class BodyLimit:
    pattern: re.Pattern[str]
    max_bytes: int
    why: str


# The first that matches the path wins; the last matches everything.
LIMITS: tuple[BodyLimit, ...] = (
    BodyLimit(
        re.compile(r"^/api/sessions/[^/]+/readings$"),
        READINGS_PER_REQUEST * READING_BYTES,
        "one reading per request, at most ~600 bytes each",
    ),
    BodyLimit(re.compile(r"^/api/auth/"), 16 * KIB, "an email and a password"),
    BodyLimit(
        re.compile(r"^/api/participants(/|$)"),
        16 * KIB,
        "a record of 12 fields (names up to 64 characters) or a survey of a few ratings",
    ),
    BodyLimit(re.compile(r"^/api/devices/"), 16 * KIB, "a device name or a 6-digit code"),
    BodyLimit(
        re.compile(r"^/api/research/(companion/evaluate|tutor)$"),
        1024 * KIB,
        "an uploaded ratings or puzzles CSV: a study's 24 users x 15 activities is 12 KiB",
    ),
    BodyLimit(
        re.compile(r"^/api/research/distributions$"),
        16 * 1024 * KIB,
        "an uploaded events export: a few sessions of 2 Hz states (about 5 MB each); a whole "
        "study goes through `insitu research distributions`, which streams (app/research/uploads)",
    ),
    BodyLimit(
        re.compile(r""),
        256 * KIB,
        "everything else is a small JSON document (a study's description is at most 2000 "
        "characters); only the research uploads above take files",
    ),
)


def limit_for(path: str) -> int:
    """The body limit, in bytes, of the route at `path`."""
    return next(limit.max_bytes for limit in LIMITS if limit.pattern.search(path))


def largest_reading() -> bytes:
    """The longest valid reading a device could send, compact: what READING_BYTES must hold."""
    number = -1.2345678901234567e-308
    return json.dumps(
        {
            "kind": "heart_rate",
            "bpm": number,
            "rr_intervals": [number] * 16,
            "at": "2026-12-31T23:59:59.999999+14:00",
        }
    ).encode()


TOO_LARGE = "the request body is too large for this route"


class BodyTooLarge(HTTPException):
    """Raised from `receive`: FastAPI passes an HTTPException through its body parsing, so the
    route answers 413 instead of 'There was an error parsing the body' (400)."""

    def __init__(self) -> None:
        super().__init__(status.HTTP_413_CONTENT_TOO_LARGE, detail=TOO_LARGE)


class BodyLimitMiddleware:
    """413 for a body over its route's limit, by Content-Length first, else by counting."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        limit = limit_for(scope["path"])
        declared = _content_length(scope)
        if declared is not None and declared > limit:
            await _refuse(send)
            return
        seen = 0
        started = False

        async def counting() -> Message:
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > limit:
                    raise BodyTooLarge
            return message

        async def watching(message: Message) -> None:
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, counting, watching)
        except BodyTooLarge:  # raised where no exception handler ran
            if started:  # the route answered before reading all of it; nothing more to say
                return
            await _refuse(send)


def _content_length(scope: Scope) -> int | None:
    for name, value in scope["headers"]:
        if name == b"content-length":
            try:
                return int(value)
            except ValueError:
                return None
    return None


async def _refuse(send: Send) -> None:
    body = json.dumps({"detail": TOO_LARGE}).encode()
    await send(
        {
            "type": "http.response.start",
            "status": 413,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(body)).encode()),
                (b"connection", b"close"),
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})
