"""Each HTTP request and websocket gets an id: in every log line it causes (app/kit/logs.py) and
in the `X-Request-ID` response header, so an operator can match a complaint to the log."""

from __future__ import annotations

import re
import uuid

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.kit import logs

# A proxy's own id is kept when it looks like one (bounded, no spaces or control characters).
FORWARDED_ID = re.compile(r"[A-Za-z0-9._-]{8,64}")


class RequestIdMiddleware:
    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        given = dict(scope.get("headers", [])).get(b"x-request-id", b"").decode("latin-1")
        request = given if FORWARDED_ID.fullmatch(given) else uuid.uuid4().hex[:16]
        token = logs.request_id.set(request)

        async def send_with_id(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                headers.append((b"x-request-id", request.encode()))
                message = {**message, "headers": headers}
            await send(message)

        try:
            # A websocket sends no http.response.start: its frames skip the wrapper (issue 35)
            await self.app(scope, receive, send_with_id if scope["type"] == "http" else send)
        finally:
            logs.request_id.reset(token)
