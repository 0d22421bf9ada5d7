"""Issue 31, row 5's resets: every replaying socket of a slow client was reset, unfinished.

A ping goes behind what was sent before it, and the client's kernel took the whole replay at
once: a client reading it steadily but slowly answered a ping (the server's, or its own
keepalive's pong) only once it had read all of it, past the deadline. The server now keeps at
most `keepalive.UNREAD_BYTES` unread by the client (app/web/keepalive.py), hears pongs while the
replay's command runs, and still closes a client that reads nothing. The keepalives' 20 s and
20 s are scaled down here to `PING_S`, on both sides, as a Python client (websockets) has them.
"""

from __future__ import annotations

import asyncio
import json
import time
from typing import Any

import httpx
import pytest
import websockets

from app.auth.models import Role
from app.bench import abuse
from app.bench.attacks import token_of
from app.kit.clock import RealClock
from app.main import create_app
from app.robot.mock import MockRobot
from app.web import keepalive
from tests.conftest import STAFF, make_settings

PING_S = (1.0, 2.0)  # interval, timeout
EVENTS = 4064  # 2.4 MB, as in the row: read at PAUSE_S an event, longer than a ping's deadline
PAUSE_S = 0.001


async def _subscribed(base: str, token: str, session_id: int, *, pings: bool = True) -> Any:
    ws = await websockets.connect(
        f"ws://{base}/ws",
        ping_interval=PING_S[0] if pings else None,  # without: a browser's
        ping_timeout=PING_S[1],
        max_size=2**22,
    )
    await ws.send(json.dumps({"id": 1, "type": "auth", "token": token}))
    assert json.loads(await ws.recv())["type"] == "result"
    subscribe = {"id": 2, "type": "session.subscribe", "session_id": session_id, "after_seq": 0}
    await ws.send(json.dumps(subscribe))
    return ws


async def _read(ws: Any, *, pause_s: float) -> tuple[int, int | None]:
    """The events read, each followed by a pause, and the close code if it closed first (0: no
    close frame, the connection reset)."""
    events = 0
    try:
        while events < EVENTS:
            if json.loads(await ws.recv()).get("type") == "event":
                events += 1
                await asyncio.sleep(pause_s)
    except websockets.ConnectionClosed as closed:
        return events, closed.rcvd.code if closed.rcvd else 0
    return events, None


@pytest.fixture
async def replaying(database_url: str) -> Any:
    app = create_app(
        make_settings(database_url), clock=RealClock(), robot_for=lambda _sid: MockRobot()
    )
    async with abuse.serving(app, ping=PING_S) as base:
        session_id = await abuse.history(app, events=EVENTS, number=5)
        async with httpx.AsyncClient(base_url=f"http://{base}") as http:
            token = await token_of(http, STAFF[Role.INSTRUCTOR])
        yield base, token, session_id


async def test_a_client_reading_its_replay_slowly_gets_all_of_it(replaying: Any) -> None:
    base, token, session_id = replaying
    ws = await _subscribed(base, token, session_id)
    began = time.monotonic()
    async with asyncio.timeout(60):
        events, closed = await _read(ws, pause_s=PAUSE_S)
    took = time.monotonic() - began
    await ws.close()
    # 5a64c22..ca070fa: its own keepalive gave up at 3 s, its pong behind 2.4 MB (1011)
    assert (events, closed) == (EVENTS, None)
    assert took > sum(PING_S), took  # it read for longer than the first ping's deadline


async def test_a_client_that_reads_nothing_is_still_closed(replaying: Any) -> None:
    base, token, session_id = replaying
    ws = await _subscribed(base, token, session_id, pings=False)  # the server's keepalive alone
    await asyncio.sleep(2 * sum(PING_S))  # it reads nothing: no pong
    async with asyncio.timeout(60):
        events, closed = await _read(ws, pause_s=0)
    # closed by the server: "keepalive ping timeout" (1011), or reset when the client's pong to a
    # ping it read late met the closed socket
    assert closed in (1011, 0), (events, closed)
    assert events * 600 < 2 * keepalive.UNREAD_BYTES  # sent: little more than the bound
