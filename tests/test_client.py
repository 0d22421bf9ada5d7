"""The Python client against a live server: the Wizard of docs/client.md runs as written, events
resume across a dropped connection each once and in order, and a device posts readings."""

from __future__ import annotations

import asyncio
import re
from pathlib import Path

import httpx
import pytest
from sqlalchemy import select

from app.auth.models import Role
from app.client import AsyncClient, CommandError
from app.sensors import service as sensors
from app.sessions.models import Session, SessionEvent
from app.settings import ROOT
from tests.conftest import STAFF
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

DOC = ROOT / "docs" / "client.md"


def the_example(doc: Path = DOC) -> str:
    (block,) = re.findall(r"```python\n(.*?)```", doc.read_text(), flags=re.DOTALL)
    return block


async def keep_time(server, until: asyncio.Future, *, limit_steps: int = 4000) -> None:
    """Move simulated time on, half a second per 5 ms, while a script runs in real time."""
    for _ in range(limit_steps):
        if until.done():
            return
        await server.clock.advance(0.5)
        await asyncio.sleep(0.005)
    raise AssertionError("the script did not finish")


async def test_the_wizard_in_docs_client_md_runs_against_a_live_server(
    database_url: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
):
    code = the_example()
    assert 15 <= len(code.strip().splitlines()) <= 25  # the issue asked for about 20 lines
    async with running_server(database_url) as server:
        await make_participant(server, await server.token(Role.INSTRUCTOR))
        email, password = STAFF[Role.INSTRUCTOR]
        monkeypatch.setenv("INSITU_URL", server.url)
        monkeypatch.setenv("INSITU_EMAIL", email)
        monkeypatch.setenv("INSITU_PASSWORD", password)
        wizard = asyncio.ensure_future(asyncio.to_thread(exec, code, {"__name__": "wizard"}))
        await keep_time(server, wizard)
        await wizard  # raises whatever the script raised
        async with server.app.state.sessionmaker() as db:
            (session,) = (await db.scalars(select(Session))).all()
            decisions = (
                await db.scalars(
                    select(SessionEvent.payload)
                    .where(SessionEvent.type == "decision")
                    .order_by(SessionEvent.seq)
                )
            ).all()
    assert session.end_reason == "the Wizard's two minutes are up"
    outcomes = [d["outcome"] for d in decisions]
    assert outcomes.count("initiated") == 1  # praised once, after a minute
    initiated = next(d for d in decisions if d["outcome"] == "initiated")
    assert (initiated["action_type"], initiated["style"]) == ("reward", "positive")
    # the warm-up walk came for style validation and the Wizard (or its timeout) accepted it
    assert outcomes[0] in ("accepted", "passive_accepted")
    assert f"session {session.id} stopped after" in capsys.readouterr().out


async def test_events_resume_after_a_dropped_connection_each_once_and_in_order(
    database_url: str,
):
    async with running_server(database_url) as server:
        pid = await make_participant(server, await server.token(Role.INSTRUCTOR))
        client = AsyncClient(server.url)
        await client.login(*STAFF[Role.INSTRUCTOR])
        assert [p["id"] for p in await client.participants()] == [pid]
        sid = (await client.start(pid))["session_id"]
        assert [s["session_id"] for s in await client.sessions()] == [sid]
        seen: list[int] = []
        done: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        clock = asyncio.ensure_future(keep_time(server, done))
        dropped = False
        async for event in client.events(sid):
            seen.append(event["seq"])
            if len(seen) == 10 and not dropped:
                dropped = True
                await client._socket.close()  # the Wi-Fi goes: the client must resume
            if len(seen) == 60:
                break
        done.set_result(None)
        await clock
        assert dropped
        assert seen == list(range(1, 61))  # no gap, no repeat
        with pytest.raises(CommandError) as refused:
            await client.answer(sid, "no-such-suggestion", "accept")
        assert refused.value.code == "unknown_suggestion"
        await client.stop(sid)
        await client.close()


async def test_a_device_posts_readings_and_a_refused_one_says_why(database_url: str):
    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.app.state.sessionmaker() as db, db.begin():
            _, device_token = await sensors.add_device(db, name="polar-h10")
        teacher = AsyncClient(server.url, token=token)
        sid = (await teacher.start(pid))["session_id"]
        device = AsyncClient(server.url, device_token=device_token)
        accepted = await device.post_reading(sid, {"kind": "heart_rate", "bpm": 121})
        assert accepted == {
            "accepted": "heart_rate",
            "values": {"bpm": 121.0},
            "device": "polar-h10",
        }
        with pytest.raises(httpx.HTTPStatusError) as refused:
            await device.post_reading(sid, {"kind": "heart_rate", "bpm": 400})
        assert refused.value.response.status_code == 422
        assert refused.value.response.json()["detail"]["code"] == "out_of_range"
        over_ws = await device.submit_reading(sid, {"kind": "speed", "value": 6, "unit": "mph"})
        assert over_ws == {"accepted": "speed", "values": {"kmh": 9.656}}
        await teacher.stop(sid)
        for client in (teacher, device):
            await client.close()


async def test_a_refused_sign_in_leaves_no_socket_and_a_good_one_then_works(database_url: str):
    async with running_server(database_url) as server:
        client = AsyncClient(server.url, token="not-a-token")
        with pytest.raises(CommandError) as refused:
            await client.sessions()
        assert refused.value.code == "unauthorized"
        assert client._socket is None
        await client.login(*STAFF[Role.INSTRUCTOR])
        assert await client.sessions() == []
        await client.close()
