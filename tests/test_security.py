"""Sign-in is rate-limited; the websocket refuses pages from other origins."""

from __future__ import annotations

import httpx
import pytest
import websockets

from app.auth.models import Role
from tests.conftest import STAFF
from tests.sessions.live import running_server


async def login(server, email: str, password: str) -> httpx.Response:
    async with httpx.AsyncClient(base_url=server.url) as http:
        return await http.post("/api/auth/login", data={"username": email, "password": password})


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_failed_sign_ins_lock_the_email_for_the_window(database_url: str) -> None:
    async with running_server(database_url) as server:
        email, password = STAFF[Role.INSTRUCTOR]
        for _ in range(5):
            assert (await login(server, email, "guess")).status_code == 401
        locked = await login(server, email, password)  # even the right password waits
        assert locked.status_code == 429
        assert 1 <= int(locked.headers["Retry-After"]) <= 60
        other, other_password = STAFF[Role.RESEARCHER]
        assert (await login(server, other, other_password)).status_code == 200  # per email
        await server.advance(61.0)  # the window passes (on the injected clock)
        assert (await login(server, email, password)).status_code == 200
        assert (await login(server, email, "guess")).status_code == 401  # counting afresh


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_websocket_checks_origin(database_url: str) -> None:
    async with running_server(database_url) as server:
        ws_url = server.url.replace("http", "ws") + "/ws"
        host = server.url.split("//")[1]
        async with websockets.connect(ws_url, origin=f"http://{host}") as ws:
            await ws.send('{"id": 1, "type": "ping"}')
            assert "pong" in await ws.recv()  # the server's own page
        with pytest.raises(websockets.InvalidStatus) as refused:
            async with websockets.connect(ws_url, origin="https://evil.example"):
                pass
        assert refused.value.response.status_code == 403
        async with websockets.connect(ws_url) as ws:  # no Origin: a device, judged by its auth
            await ws.send('{"id": 1, "type": "ping"}')
            assert "pong" in await ws.recv()
