"""Issue 17, items 3 and 7: `insitu staff remove`, `insitu staff role` and `insitu device revoke`,
run as processes of their own against a live server's database: tokens end, sockets close."""

from __future__ import annotations

import asyncio
import json

import httpx
import pytest
import websockets

from app.auth import principals
from app.auth.models import Role
from app.sensors import service as sensors
from tests.conftest import STAFF
from tests.sessions.live import running_server
from tests.test_cli import insitu


async def _me(server, token: str) -> httpx.Response:
    async with httpx.AsyncClient(base_url=server.url) as http:
        return await http.get("/api/auth/me", headers={"Authorization": f"Bearer {token}"})


async def _open(server, **auth) -> websockets.ClientConnection:
    ws = await websockets.connect(server.url.replace("http", "ws") + "/ws")
    await ws.send(json.dumps({"id": 1, "type": "auth", **auth}))
    assert json.loads(await ws.recv())["success"] is True
    return ws


async def _close_code(ws) -> int | None:
    with pytest.raises(websockets.ConnectionClosed):
        async with asyncio.timeout(5):
            while True:
                await ws.recv()
    return ws.close_code


async def _run(*args: str, database_url: str):
    return await asyncio.to_thread(insitu, *args, database_url=database_url)


@pytest.fixture(autouse=True)
def quick_sweep(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(principals, "SWEEP_S", 0.2)


class TestStaffCommands:
    async def test_staff_role_ends_the_tokens_and_sockets_of_the_account(self, database_url: str):
        async with running_server(database_url) as server:
            token = await server.token(Role.INSTRUCTOR)
            ws = await _open(server, token=token)
            done = await _run(
                "staff", "role", "--email", STAFF[Role.INSTRUCTOR][0].upper(), "--role",
                "researcher", database_url=database_url,
            )  # fmt: skip
            assert done.returncode == 0, done.stderr
            assert "instructor@test.lab is now researcher" in done.stdout
            assert (await _me(server, token)).status_code == 401
            assert await _close_code(ws) == 4003
            fresh = await server.token(Role.INSTRUCTOR)
            assert (await _me(server, fresh)).json()["role"] == "researcher"

    async def test_staff_remove_ends_the_tokens_and_sockets_of_the_account(self, database_url: str):
        async with running_server(database_url) as server:
            token = await server.token(Role.ADMIN)
            ws = await _open(server, token=token)
            done = await _run(
                "staff", "remove", "--email", STAFF[Role.ADMIN][0], database_url=database_url
            )
            assert done.returncode == 0, done.stderr
            assert (await _me(server, token)).status_code == 401
            assert await _close_code(ws) == 4003
            again = await _run(
                "staff", "remove", "--email", STAFF[Role.ADMIN][0], database_url=database_url
            )
            assert again.returncode == 2 and "no staff account" in again.stderr


class TestDeviceRevoke:
    async def test_device_revoke_ends_the_token_and_closes_the_devices_sockets(
        self, database_url: str
    ):
        async with running_server(database_url) as server:
            async with server.app.state.sessionmaker() as db, db.begin():
                _, token = await sensors.add_device(db, name="polar-h10")
            ws = await _open(server, device_token=token)
            done = await _run("device", "revoke", "--name", "polar-h10", database_url=database_url)
            assert done.returncode == 0, done.stderr
            assert "revoked sensor device polar-h10" in done.stdout
            assert await _close_code(ws) == 4003
            async with httpx.AsyncClient(base_url=server.url) as http:
                posted = await http.post(
                    "/api/sessions/1/readings",
                    json={"kind": "heart_rate", "bpm": 90},
                    headers={"X-Device-Token": token},
                )
            assert posted.status_code == 401
            unknown = await _run("device", "revoke", "--name", "nope", database_url=database_url)
            assert unknown.returncode == 2 and "no device called 'nope'" in unknown.stderr
