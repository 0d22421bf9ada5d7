"""The web edge, in one place: turns, allowed hosts, security headers, body limits, odd text.

Order matters, outermost first: a request waits for its turn of the loop (app/web/turns.py);
every answer, refusals included, carries the security headers; a wrong Host is refused before
anything else is looked at (400 on HTTP, 403 on a websocket); a body over its route's limit is
refused (413) before the odd-text check buffers it to look for NUL and lone surrogates (422).
"""

from __future__ import annotations

import socket
from urllib.parse import urlsplit

from fastapi import FastAPI
from starlette._utils import parse_host_header
from starlette.middleware.trustedhost import TrustedHostMiddleware

from app.settings import Settings
from app.web.headers import SecurityHeadersMiddleware
from app.web.limits import BodyLimitMiddleware
from app.web.requests import RequestIdMiddleware
from app.web.text import OddTextMiddleware
from app.web.turns import TurnsMiddleware

DEFAULT_PORTS = {"http": 80, "https": 443, "ws": 80, "wss": 443}


def install(app: FastAPI, settings: Settings) -> None:
    """Adds the edge's middleware to `app` (Starlette runs the last added first)."""
    app.add_middleware(OddTextMiddleware)
    app.add_middleware(BodyLimitMiddleware)
    app.add_middleware(TrustedHostMiddleware, allowed_hosts=settings.web.allowed_hosts)
    app.add_middleware(SecurityHeadersMiddleware)
    app.add_middleware(RequestIdMiddleware)  # even a refusal's log line has its id
    app.add_middleware(TurnsMiddleware)  # outermost: a burst goes in a few per turn of the loop


def origin_allowed(origin: str, *, host: str | None, settings: Settings) -> bool:
    """May a page from `origin` open this server's websocket, asked with this `Host` header?

    An origin listed in `auth.allowed_origins` may. Otherwise the page must come from a host
    this server answers to (`web.allowed_hosts`), never just from whatever the client put in
    `Host` (DNS rebinding), and from the very host and port the socket was asked at: another
    program on localhost:3000 is another origin. A proxy that sends `Host` without the port
    (nginx's `$host`) leaves the port unknown, and then only the host name is compared.
    """
    if origin in settings.auth.allowed_origins:
        return True
    try:
        parts = urlsplit(origin)
        origin_port = parts.port or DEFAULT_PORTS.get(parts.scheme)
    except ValueError:  # "http://x:99999": not a URL a browser sends
        return False
    if parts.hostname is None or parts.scheme not in ("http", "https"):
        return False
    origin_host = f"[{parts.hostname}]" if ":" in parts.hostname else parts.hostname
    if not host_allowed(origin_host, settings.web.allowed_hosts):
        return False
    asked = parse_host_header(host)
    if asked is None or asked.host.lower() != origin_host:
        return False
    return asked.port is None or int(asked.port) == origin_port


def bound_names(bind: str, allowed: list[str]) -> list[str]:
    """The names `insitu serve --host bind` answers to that `allowed` lacks: the address itself,
    or, bound to every interface, this machine's name and addresses (a tablet on the gym's
    network opens http://<laptop's address>:8000)."""
    if bind in ("0.0.0.0", "::", ""):
        name = socket.gethostname()
        try:
            found = {str(info[4][0]) for info in socket.getaddrinfo(name, None)}
        except OSError:  # a name the resolver does not know
            found = set()
        names = [name, *sorted(found)]
    else:
        names = [bind]
    bracketed = [f"[{n}]" if ":" in n else n for n in names]
    return [n for n in dict.fromkeys(bracketed) if not host_allowed(n, allowed)]


def host_allowed(name: str, patterns: list[str]) -> bool:
    """As TrustedHostMiddleware matches: exactly, `*` for any, `*.example.com` for subdomains."""
    name = name.lower()
    for pattern in (p.lower() for p in patterns):
        if pattern == "*" or name == pattern:
            return True
        if pattern.startswith("*.") and name.endswith(pattern[1:]):
            return True
    return False
