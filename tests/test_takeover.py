"""Two real server processes on PostgreSQL and Redis: one runs a session, a tablet watches on
the other; the owner is killed with SIGKILL and the other takes the session over, with nothing
lost and nothing applied twice."""

from __future__ import annotations

import asyncio
import json
import signal
import time
import uuid

import httpx
import pytest
import websockets

from app.auth.models import Role
from app.bench import process
from tests.conftest import STAFF, TEST_SECRET
from tests.test_participants import participant
from tests.test_redis_hub import REDIS, redis_or_skip


class Tablet:
    def __init__(self, ws) -> None:
        self.ws, self.n, self.events = ws, 0, []

    async def call(self, type_: str, **body) -> dict:
        self.n += 1
        await self.ws.send(json.dumps({"id": self.n, "type": type_, **body}))
        while True:
            message = json.loads(await asyncio.wait_for(self.ws.recv(), 10))
            if message.get("type") == "event":
                self.events.append(message)
            elif message.get("id") == self.n:
                assert message["type"] == "result", message
                return message["result"]

    async def until(self, found, limit_s: float) -> None:
        deadline = time.monotonic() + limit_s
        while not found():
            assert time.monotonic() < deadline, "waited too long"
            message = json.loads(await asyncio.wait_for(self.ws.recv(), limit_s))
            if message.get("type") == "event":
                self.events.append(message)


async def sign_in(base: str) -> str:
    email, password = STAFF[Role.INSTRUCTOR]
    async with httpx.AsyncClient(base_url=base) as http:
        answer = await http.post("/api/auth/login", data={"username": email, "password": password})
    return str(answer.json()["access_token"])


@pytest.mark.parametrize("backend", ["postgres"], indirect=True)
async def test_a_killed_owners_session_is_taken_over(database_url: str) -> None:
    await redis_or_skip()
    env = {
        "APP_DATABASE_URL": database_url,
        "APP_ENVIRONMENT": "development",
        "APP_AUTH__SECRET_KEY": TEST_SECRET,
        "APP_REDIS_URL": REDIS,
        "APP_REDIS_PREFIX": f"insitu-takeover-{uuid.uuid4().hex[:8]}",
    }
    owner, a = await asyncio.to_thread(process.serve, env)
    other, b = await asyncio.to_thread(process.serve, env)
    try:
        token_a, token_b = await sign_in(a), await sign_in(b)
        async with httpx.AsyncClient(base_url=a) as http:
            made = await http.post(
                "/api/participants",
                json=participant(code="M01"),
                headers={"Authorization": f"Bearer {token_a}"},
            )
        pid = made.json()["id"]
        async with (
            websockets.connect(a.replace("http", "ws") + "/ws") as ws_a,
            websockets.connect(b.replace("http", "ws") + "/ws") as ws_b,
        ):
            on_a, on_b = Tablet(ws_a), Tablet(ws_b)
            await on_a.call("auth", token=token_a)
            await on_b.call("auth", token=token_b)
            sid = (await on_a.call("session.start", participant_id=pid))["session_id"]
            await on_b.call("session.subscribe", session_id=sid, after_seq=0)
            await on_b.until(
                lambda: sum(m["event"]["type"] == "state" for m in on_b.events) >= 4, 10
            )
            killed_at = time.monotonic()
            owner.send_signal(signal.SIGKILL)
            owner.wait(timeout=10)
            await on_b.until(
                lambda: any(m["event"]["type"] == "session_resumed" for m in on_b.events), 30
            )
            took = time.monotonic() - killed_at
            print(f"\ntakeover after kill -9: {took:.1f} s")
            await on_b.until(
                lambda: (
                    sum(
                        m["event"]["type"] == "state"
                        for m in on_b.events
                        if m["event"].get("session_id") == sid
                    )
                    >= 10
                ),
                10,
            )
            # the session now runs on b: teaching it there works
            await on_b.call("action.initiate", session_id=sid, action_type="time", style="positive")
            await on_b.until(lambda: any(m["event"]["type"] == "decision" for m in on_b.events), 10)
        seqs = [m["seq"] for m in on_b.events if m["event"].get("session_id") == sid]
        assert seqs == list(range(1, len(seqs) + 1))  # in order, nothing lost, nothing twice
        resumed = next(m for m in on_b.events if m["event"]["type"] == "session_resumed")
        assert resumed["event"]["after_seq"] == resumed["seq"] - 1  # carries on the dead log
        assert took < 15
    finally:
        for p in (owner, other):
            if p.poll() is None:
                process.stop(p)


@pytest.mark.parametrize("backend", ["postgres"], indirect=True)
async def test_bench_across_two_processes(database_url: str) -> None:
    from app.bench import load

    await redis_or_skip()
    env = {
        "APP_DATABASE_URL": database_url,
        "APP_ENVIRONMENT": "development",
        "APP_AUTH__SECRET_KEY": TEST_SECRET,
        "APP_REDIS_URL": REDIS,
        "APP_REDIS_PREFIX": f"insitu-bench-{uuid.uuid4().hex[:8]}",
        "APP_SESSION__SIMULATED_SENSORS": "false",
    }
    a, url_a = await asyncio.to_thread(process.serve, env)
    b, url_b = await asyncio.to_thread(process.serve, env)
    try:
        report = await asyncio.to_thread(
            load.run,
            sessions=2,
            seconds=4,
            servers=[url_a, url_b],
            pids=[a.pid, b.pid],
            staff=STAFF[Role.INSTRUCTOR],
        )
    finally:
        process.stop(a)
        process.stop(b)
    assert report["servers"] == 2 and report["sessions"] == 2
    assert report["events_lost"] == 0 and report["events_received"] > 0
    # each session's tablet was on the other process: its states crossed Redis
    assert report["tick_to_tablet_ms"]["count"] >= 2 * 6
    assert report["command_errors"] == 0
