"""Security headers on every response, and a Content-Security-Policy that forbids inline script.

A staff-entered name put through `innerHTML` once ran script on the tablet and read an admin's
bearer token from `sessionStorage` (issue 17). The pages now build their DOM with `textContent`;
the policy is the second wall: even markup that slipped in cannot run script, load a plugin,
rebase relative links, or be framed by another site (clickjacking the tablet's buttons).
"""

from __future__ import annotations

import base64
import hashlib
import re

from starlette.types import ASGIApp, Message, Receive, Scope, Send

# Every page, script, stylesheet and socket is this server's own (no CDN: the gym may be
# offline). `data:` images: uPlot and the SVG photos of the companion draw none from the network.
PAGE_POLICY = "; ".join(
    [
        "default-src 'self'",
        "script-src 'self'",
        "style-src 'self'",
        "img-src 'self' data:",
        "connect-src 'self'",  # CSP3: also this host's ws: and wss:
        "object-src 'none'",
        "base-uri 'none'",
        "form-action 'self'",
        "frame-ancestors 'none'",
    ]
)

# /docs and /redoc (app/web/docs.py) load Swagger UI and ReDoc from /static/vendor and start them
# with an inline script. That script is allowed by its hash, computed from the page as it is sent,
# so no inline script is allowed wholesale even there; their stylesheets do need inline styles.
DOCS_PATHS = frozenset({"/docs", "/docs/oauth2-redirect", "/redoc"})
DOCS_POLICY = "; ".join(
    [
        "default-src 'self'",
        "script-src 'self' {hashes}",
        "style-src 'self' 'unsafe-inline'",
        "img-src 'self' data:",
        "worker-src 'self' blob:",  # ReDoc's search runs in a worker
        "connect-src 'self'",
        "object-src 'none'",
        "base-uri 'none'",
        "frame-ancestors 'none'",
    ]
)

COMMON: tuple[tuple[bytes, bytes], ...] = (
    (b"x-frame-options", b"DENY"),  # frame-ancestors for browsers that predate CSP 2
    (b"x-content-type-options", b"nosniff"),  # an upload or JSON is never run as script
    (b"referrer-policy", b"no-referrer"),  # session ids in URLs stay on this server
)
INLINE_SCRIPT = re.compile(rb"<script>(.*?)</script>", re.DOTALL)


def inline_script_hashes(html: bytes) -> str:
    """The CSP sources that allow exactly the inline scripts of `html`."""
    digests = (hashlib.sha256(script).digest() for script in INLINE_SCRIPT.findall(html))
    return " ".join(f"'sha256-{base64.b64encode(d).decode()}'" for d in digests)


class SecurityHeadersMiddleware:
    """Adds the headers above to every HTTP response (pages, API, static files, errors)."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        if scope["path"] in DOCS_PATHS:
            await self._docs(scope, receive, send)
            return

        async def with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                message["headers"] = [
                    *_without_ours(message.get("headers", [])),
                    *COMMON,
                    (b"content-security-policy", PAGE_POLICY.encode()),
                ]
            await send(message)

        await self.app(scope, receive, with_headers)

    async def _docs(self, scope: Scope, receive: Receive, send: Send) -> None:
        start: Message | None = None
        chunks: list[bytes] = []

        async def held(message: Message) -> None:
            nonlocal start
            if message["type"] == "http.response.start":
                start = message  # held until the page is whole: its hashes go in the header
                return
            if message["type"] != "http.response.body" or start is None:
                await send(message)
                return
            chunks.append(message.get("body", b""))
            if message.get("more_body", False):
                return
            body = b"".join(chunks)
            policy = DOCS_POLICY.format(hashes=inline_script_hashes(body))
            start["headers"] = [
                *_without_ours(start.get("headers", [])),
                *COMMON,
                (b"content-security-policy", policy.encode()),
            ]
            await send(start)
            await send({"type": "http.response.body", "body": body})

        await self.app(scope, receive, held)


def _without_ours(headers: list[tuple[bytes, bytes]]) -> list[tuple[bytes, bytes]]:
    ours = {name for name, _ in COMMON} | {b"content-security-policy"}
    return [(name, value) for name, value in headers if name.lower() not in ours]
