"""Pairing a screen: names that fit their column, and a code never spent on a failed pairing."""

from __future__ import annotations

import uuid
from typing import Any

import httpx
import pytest
from sqlalchemy.exc import OperationalError

from app.auth import pairing
from app.auth.models import Role
from app.sensors import service
from app.sensors.models import NAME_MAX
from tests.sessions.live import Server, running_server
from tests.test_redis_hub import REDIS, redis_or_skip


async def _code(server: Server, name: str) -> str:
    token = await server.token(Role.INSTRUCTOR)
    async with httpx.AsyncClient(base_url=server.url) as http:
        issued = await http.post(
            "/api/devices/pairing",
            json={"name": name},
            headers={"Authorization": f"Bearer {token}"},
        )
    assert issued.status_code == 201, issued.text
    return str(issued.json()["code"])


def _screen(server: Server) -> httpx.AsyncClient:
    """The screen's side, in process: a failure inside the app is the 500 a screen would get."""
    transport = httpx.ASGITransport(app=server.app, raise_app_exceptions=False)
    return httpx.AsyncClient(transport=transport, base_url="http://insitu.test")


def test_a_numbered_name_is_cut_before_its_number() -> None:
    name = "k" * NAME_MAX
    assert pairing.numbered(name, 1) == name
    assert pairing.numbered(name, 2) == "k" * (NAME_MAX - 4) + " (2)"
    assert pairing.numbered(name, 10) == "k" * (NAME_MAX - 5) + " (10)"
    assert pairing.numbered("kiosk", 3) == "kiosk (3)"


async def test_screens_paired_under_a_name_of_64_characters_get_names_that_fit(
    database_url: str,
) -> None:
    long = "treadmill kiosk by the window in the north hall of the gym, no 2"
    assert len(long) == NAME_MAX
    async with running_server(database_url) as server, _screen(server) as screen:
        names = []
        for _ in range(3):
            paired = await screen.post(
                "/api/devices/pair", json={"code": await _code(server, long)}
            )
            assert paired.status_code == 200, paired.text  # was a 500 on PostgreSQL
            names.append(paired.json()["name"])
            async with server.client(device_token=paired.json()["token"]) as kiosk:
                assert kiosk.socket is not None  # the token works
    assert names == [long, long[: NAME_MAX - 4] + " (2)", long[: NAME_MAX - 4] + " (3)"]
    assert all(len(n) <= NAME_MAX for n in names)  # SQLite would have kept 68


@pytest.mark.parametrize("redis", [False, True], ids=["one process", "codes in Redis"])
async def test_a_failed_pairing_leaves_its_code_good(
    database_url: str, monkeypatch: pytest.MonkeyPatch, redis: bool
) -> None:
    shared: dict[str, Any] = {}
    if redis:
        await redis_or_skip()
        shared = {"redis_url": REDIS, "redis_prefix": f"insitu-test-{uuid.uuid4().hex[:8]}"}
    real = service.add_device
    failures = [OperationalError("INSERT", {}, Exception("the database went away"))]

    async def flaky(*args: Any, **kwargs: Any) -> Any:
        if failures:
            raise failures.pop()
        return await real(*args, **kwargs)

    monkeypatch.setattr(service, "add_device", flaky)
    async with running_server(database_url, **shared) as server, _screen(server) as screen:
        code = await _code(server, "kiosk 4")
        failed = await screen.post("/api/devices/pair", json={"code": code})
        assert failed.status_code == 500
        again = await screen.post("/api/devices/pair", json={"code": code})
        assert again.status_code == 200, again.text  # was 404: the code was spent
        assert again.json()["name"] == "kiosk 4"
        spent = await screen.post("/api/devices/pair", json={"code": code})
        assert spent.status_code == 404  # and once paired, it is spent
