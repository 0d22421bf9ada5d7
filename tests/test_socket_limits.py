"""Sockets per principal (issue 31: 3,000 sockets on one kiosk token were all accepted): past
`sockets_per_principal` open sockets, an account's or a device's next `auth` is refused and its
socket closed with 4029; a closed socket frees its place."""

from __future__ import annotations

import asyncio
import json

import httpx
import websockets

from app.auth.models import Role
from app.realtime.connection import TOO_MANY_CLOSE
from app.settings import AuthSettings
from tests.conftest import TEST_SECRET
from tests.sessions.live import running_server

LIMIT = 3  # the setting under test; 32 by default


async def _auth(url: str, **auth: object) -> websockets.ClientConnection:
    """A socket that sent `auth` and heard its answer, or was closed for it."""
    ws = await websockets.connect(url.replace("http", "ws") + "/ws")
    await ws.send(json.dumps({"id": 1, "type": "auth", **auth}))
    try:
        answer = json.loads(await asyncio.wait_for(ws.recv(), 5))
        assert answer["type"] == "result", answer
    except websockets.ConnectionClosed:
        pass
    return ws


async def _refused(ws: websockets.ClientConnection) -> tuple[int | None, str | None]:
    try:
        await asyncio.wait_for(ws.recv(), 5)
    except websockets.ConnectionClosed:
        return ws.close_code, ws.close_reason
    raise AssertionError("the socket was left open")


async def test_a_kiosk_token_and_an_account_get_only_so_many_sockets(database_url: str) -> None:
    auth = AuthSettings(secret_key=TEST_SECRET, sockets_per_principal=LIMIT)
    async with running_server(database_url, auth=auth) as server:
        token = await server.token(Role.INSTRUCTOR)
        async with httpx.AsyncClient(base_url=server.url) as http:
            issued = await http.post(
                "/api/devices/pairing",
                json={"name": "kiosk 1"},
                headers={"Authorization": f"Bearer {token}"},
            )
            paired = await http.post("/api/devices/pair", json={"code": issued.json()["code"]})
        kiosk = {"device_token": paired.json()["token"]}
        for principal in (kiosk, {"token": token}):
            held = [await _auth(server.url, **principal) for _ in range(LIMIT)]
            assert all(ws.close_code is None for ws in held)
            extra = await _auth(server.url, **principal)
            code, reason = await _refused(extra)
            assert code == TOO_MANY_CLOSE
            assert reason is not None and f"{LIMIT} sockets are open" in reason
            await held[0].close()  # one goes: its place is free again
            await asyncio.sleep(0.2)
            again = await _auth(server.url, **principal)
            assert again.close_code is None
            await again.send(json.dumps({"id": 2, "type": "ping"}))
            assert json.loads(await asyncio.wait_for(again.recv(), 5))["result"] == {"pong": True}
            for ws in [*held[1:], again]:
                await ws.close()
        # another principal is not counted with these
        other = await _auth(server.url, token=await server.token(Role.RESEARCHER))
        assert other.close_code is None
        await other.close()
