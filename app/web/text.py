"""Text no database can store is refused with 422 at the edge, before any route sees it.

PostgreSQL refuses a NUL (U+0000) in text, and no UTF-8 encoder takes a lone surrogate (U+D800 to
U+DFFF without its pair), so both ended as 500s deep in a route (a pairing code, a login name, a
participant's name, the filters of the analyses, an export's `participant=P%00`). They are never
meaningful input. One ASGI middleware looks at every path, query string, form field and JSON
string (keys too), after decoding, as the route would see them: `json.loads` turns `"\\ud800"`
into a lone surrogate, and `%00` in a query is a NUL. A shared Pydantic type would have to be
remembered in every schema, query parameter and header by everyone who adds a route; the
middleware also covers the routes of tomorrow. The body is read here only for JSON and form
requests, which the body limit (app/web/limits.py, outside this one) has already bounded.

It runs before any route, for anyone, on the event loop that ticks the live sessions, so it
looks at the raw bytes first (issue 31: decoding a 16 MiB `["","",...]` and walking its 5.6 M
strings took 26 s on the loop, before the 401): odd text can only come from a NUL byte, a
UTF-8-encoded surrogate (`\\xed\\xa0`-`\\xed\\xbf`) or an escape `\\u0000` / `\\udXXX`, and
`bytes.find` rules all three out at memory speed (16 MiB in ~10 ms). Only a body that has
one is decoded, in a worker thread, to name the field; past `EXACT_BYTES` it is refused
without being decoded (the raw bytes are proof enough, checked escape by escape).
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from typing import Any
from urllib.parse import parse_qsl

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.kit import workers

ODD = re.compile("[\x00\ud800-\udfff]")  # json.loads joins a valid pair into one code point
# The raw forms of odd text in a JSON body: a surrogate written as UTF-8 (json.loads decodes
# bytes with "surrogatepass"), or a NUL or surrogate escape but a valid pair (one code point).
RAW_SURROGATE = re.compile(rb"\xed[\xa0-\xbf]")
# A high surrogate escape not followed by a low one (a literal start: sre's fast search).
LONE_HIGH = re.compile(rb"\\ud[89ab][0-9a-f]{2}(?!\\ud[c-f])")
# Bodies up to this size that look odd are decoded (in a thread) to name the field, as the
# route would; a bigger one (only the research uploads may be) is refused as a whole.
EXACT_BYTES = 256 * 1024


def odd(text: str) -> str | None:
    """What is wrong with `text` for storage, or None if nothing is."""
    found = ODD.search(text)
    if found is None:
        return None
    if found.group() == "\x00":
        return "text may not contain NUL (U+0000)"
    return "text may not contain a lone surrogate (U+D800 to U+DFFF)"


def _walk(value: Any, where: tuple[str | int, ...]) -> Iterator[tuple[tuple[str | int, ...], str]]:
    stack: list[tuple[Any, tuple[str | int, ...]]] = [(value, where)]
    while stack:  # by hand: a body nested thousands deep must not exhaust Python's recursion
        item, at = stack.pop()
        if isinstance(item, str):
            yield at, item
        elif isinstance(item, dict):
            for key, inner in item.items():
                yield (*at, key), key
                stack.append((inner, (*at, key)))
        elif isinstance(item, list):
            stack.extend((inner, (*at, i)) for i, inner in enumerate(item))


def first_odd_text(value: Any, where: tuple[str | int, ...]) -> dict[str, Any] | None:
    """The first string in a decoded value (keys included) that cannot be stored, as a 422 error."""
    for at, text in _walk(value, where):
        problem = odd(text)
        if problem is not None:
            return {"loc": [str(part)[:100] for part in at], "msg": problem, "type": "odd_text"}
    return None


def _json_like(content_type: str) -> bool:
    # FastAPI parses a body without a content type as JSON too
    kind = content_type.split(";")[0].strip().lower()
    return kind == "" or kind == "application/json" or kind.endswith("+json")


def _header(scope: Scope, name: bytes) -> str:
    for key, value in scope["headers"]:
        if key == name:
            return str(value.decode("latin-1"))
    return ""


def _query(scope: Scope) -> dict[str, Any] | None:
    # Starlette's own reading of the query string: %-decoded as UTF-8, latin-1 before that
    pairs = parse_qsl(scope.get("query_string", b"").decode("latin-1"), keep_blank_values=True)
    for name, value in pairs:
        for text in (name, value):
            problem = odd(text)
            if problem is not None:
                return {"loc": ["query", name[:100]], "msg": problem, "type": "odd_text"}
    return None


def suspect_json(body: bytes) -> str | None:
    """What odd text a JSON body's raw bytes hold, or None if they cannot hold any: C-speed
    searches first, so an ordinary body (no escape at all) costs one pass of `bytes.find`."""
    if b"\x00" in body:
        return "text may not contain NUL (U+0000)"  # raw in UTF-8 JSON, or UTF-16/32 text
    lone = "text may not contain a lone surrogate (U+D800 to U+DFFF)"
    if b"\xed" in body and RAW_SURROGATE.search(body):
        return lone
    if b"\\u" not in body:
        return None
    # Escaped backslashes out first, left to right as JSON reads them (`\\\\u0000` is text),
    # so every `\\u` left is an escape; all in C: a 16 MiB body of emoji takes ~0.2 s.
    escapes = body.replace(b"\\\\", b"__").lower()
    if b"\\u0000" in escapes:
        return "text may not contain NUL (U+0000)"
    if LONE_HIGH.search(escapes):
        return lone
    # Every high escape is followed by a low one, so any low beyond their number is lone.
    highs = sum(escapes.count(b"\\ud" + digit) for digit in (b"8", b"9", b"a", b"b"))
    lows = sum(escapes.count(b"\\ud" + digit) for digit in (b"c", b"d", b"e", b"f"))
    return lone if lows > highs else None


def suspect_form(body: bytes) -> str | None:
    """The same for a form: parse_qsl decodes %XX as UTF-8 with replacement, so only NUL."""
    if b"\x00" in body or b"%00" in body:
        return "text may not contain NUL (U+0000)"
    return None


async def _check_body(body: bytes, content_type: str) -> dict[str, Any] | None:
    form = content_type.split(";")[0].strip().lower() == "application/x-www-form-urlencoded"
    if len(body) > EXACT_BYTES:  # the scan itself goes to a thread: it holds the loop ~10 ms
        problem = await workers.run(suspect_form if form else suspect_json, body)
    else:
        problem = (suspect_form if form else suspect_json)(body)
    if problem is None:
        return None
    if len(body) > EXACT_BYTES:
        return {"loc": ["body"], "msg": problem, "type": "odd_text"}
    return await workers.run(_body, body, content_type)  # which field, as the route sees it


def _body(body: bytes, content_type: str) -> dict[str, Any] | None:
    kind = content_type.split(";")[0].strip().lower()
    if kind == "application/x-www-form-urlencoded":
        form = parse_qsl(body.decode("latin-1"), keep_blank_values=True)
        return first_odd_text(dict(form), ("body",))
    try:
        decoded = json.loads(body)
    except (ValueError, RecursionError):
        return None  # not JSON: the route's own parsing answers that
    return first_odd_text(decoded, ("body",))


class OddTextMiddleware:
    """422 for a NUL or a lone surrogate in the path, the query or a JSON or form body."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        problem = _query(scope)
        path_problem = odd(scope["path"])
        if path_problem is not None:
            problem = {"loc": ["path"], "msg": path_problem, "type": "odd_text"}
        if problem is None and scope["type"] == "http":
            content_type = _header(scope, b"content-type")
            form = content_type.lower().startswith("application/x-www-form-urlencoded")
            if scope["method"] in ("POST", "PUT", "PATCH") and (_json_like(content_type) or form):
                body, receive = await _buffer(receive)
                problem = await _check_body(body, content_type) if body else None
        if problem is None:
            await self.app(scope, receive, send)
        elif scope["type"] == "websocket":
            await send({"type": "websocket.close", "code": 1008, "reason": problem["msg"]})
        else:
            await _refuse(send, problem)


async def _buffer(receive: Receive) -> tuple[bytes, Receive]:
    """The whole body, and a `receive` that gives it again before anything else."""
    chunks: list[bytes] = []
    while True:
        message = await receive()
        if message["type"] != "http.request":
            break
        chunks.append(message.get("body", b""))
        if not message.get("more_body", False):
            break
    body = b"".join(chunks)
    replayed = False

    async def again() -> Message:
        nonlocal replayed
        if not replayed:
            replayed = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()

    return body, again


async def _refuse(send: Send, problem: dict[str, Any]) -> None:
    body = json.dumps({"detail": [problem]}).encode()
    await send(
        {
            "type": "http.response.start",
            "status": 422,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(body)).encode()),
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})
