"""kill -9 of a real server mid-session: what was told was committed, and the restart closes the
interrupted session with its reason and rebuilds the identical learner."""

from __future__ import annotations

import asyncio
import json
import signal
import subprocess
import time

import httpx
import pytest
import websockets
from sqlalchemy import select

from app.bench import process
from app.db import create_engine, create_sessionmaker
from app.sessions.models import Session, SessionEvent
from app.sessions.service import INTERRUPTED
from tests.test_cli import _env
from tests.test_participants import participant

INSTRUCTOR = ("instructor@insitu.local", "instructor-demo")


def start(database_url: str) -> tuple[subprocess.Popen[bytes], str]:
    env = {**_env(database_url), "APP_SESSION__MIN_INTERVAL_S": "1"}
    return process.serve(env)


async def sign_in(base: str) -> str:
    async with httpx.AsyncClient(base_url=base) as http:
        answer = await http.post(
            "/api/auth/login", data={"username": INSTRUCTOR[0], "password": INSTRUCTOR[1]}
        )
    return str(answer.json()["access_token"])


PUSHED: list[dict] = []  # events that arrived while a command waited for its answer


async def call(ws, n: int, type_: str, **body) -> dict:
    await ws.send(json.dumps({"id": n, "type": type_, **body}))
    while True:
        message = json.loads(await ws.recv())
        if message.get("type") == "event":
            PUSHED.append(message)
        elif message.get("id") == n:
            assert message["type"] == "result", message
            return message["result"]


async def next_event(ws) -> dict:
    if PUSHED:
        return PUSHED.pop(0)
    while True:
        message = json.loads(await asyncio.wait_for(ws.recv(), 5))
        if message.get("type") == "event":
            return message


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_kill_9_mid_session(empty_database_url: str) -> None:
    PUSHED.clear()
    server, base = start(empty_database_url)
    try:
        token = await sign_in(base)
        async with httpx.AsyncClient(base_url=base) as http:
            made = await http.post(
                "/api/participants",
                json=participant(code="K01"),
                headers={"Authorization": f"Bearer {token}"},
            )
        pid = made.json()["id"]
        seen: list[dict] = []
        async with websockets.connect(base.replace("http", "ws") + "/ws") as ws:
            await call(ws, 1, "auth", token=token)
            sid = (await call(ws, 2, "session.start", participant_id=pid))["session_id"]
            await call(ws, 3, "session.subscribe", session_id=sid, after_seq=0)
            n = 4
            for action in (("time", "positive"), ("reward", "positive"), ("time", "positive")):
                await asyncio.sleep(1.2)
                await call(
                    ws, n, "action.initiate", session_id=sid, action_type=action[0], style=action[1]
                )
                n += 1
            deadline = time.monotonic() + 3
            while time.monotonic() < deadline:
                seen.append(await next_event(ws))
            seen[:0] = PUSHED  # what came in while the commands waited came first
            PUSHED.clear()
            server.send_signal(signal.SIGKILL)  # no shutdown, no cleanup
            server.wait(timeout=10)
        states = [m for m in seen if m["event"]["type"] == "state"]
        assert states, "the tablet saw the session run"
        thresholds = states[-1]["event"]["thresholds"]
        told = {m["seq"] for m in seen}

        database = create_engine(empty_database_url)
        async with create_sessionmaker(database)() as db:
            logged = set(
                (
                    await db.scalars(select(SessionEvent.seq).where(SessionEvent.session_id == sid))
                ).all()
            )
            status = (await db.get(Session, sid)).status
        await database.dispose()
        assert told <= logged  # everything a tablet was told had been committed
        assert status == "running"  # the kill left it so

        server, base = start(empty_database_url)  # the restart
        async with websockets.connect(base.replace("http", "ws") + "/ws") as ws:
            token = await sign_in(base)
            await call(ws, 1, "auth", token=token)
            replay = await call(ws, 2, "session.subscribe", session_id=sid, after_seq=max(told))
            assert replay["replayed"] >= 1
            missed = []
            while not any(m["event"]["type"] == "session_ended" for m in missed):
                missed.append(await next_event(ws))
            ended = missed[-1]["event"]
            assert ended["status"] == "aborted" and ended["reason"] == INTERRUPTED
            # the learner rebuilt from the stored instances has the thresholds it had
            second = (await call(ws, 3, "session.start", participant_id=pid))["session_id"]
            await call(ws, 4, "session.subscribe", session_id=second, after_seq=0)
            while True:
                message = await next_event(ws)
                if message["event"]["session_id"] == second and message["event"]["type"] == "state":
                    assert message["event"]["thresholds"] == thresholds
                    break
        database = create_engine(empty_database_url)
        async with create_sessionmaker(database)() as db:
            session = await db.get(Session, sid)
            assert (session.status, session.end_reason) == ("aborted", INTERRUPTED)
        await database.dispose()
    finally:
        server.send_signal(signal.SIGINT)
        server.wait(timeout=30)
