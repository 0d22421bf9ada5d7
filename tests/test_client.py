"""The Python client against a live server: the Wizard of docs/client.md runs as written, events
resume across a dropped connection each once and in order, and a device posts readings."""

from __future__ import annotations

import asyncio
import csv
import gc
import io
import re
import zipfile
from datetime import datetime
from pathlib import Path

import httpx
import pytest
from sqlalchemy import select

from app.auth.models import Role
from app.client import AsyncClient, CommandError, NotFound, UnknownSuggestion, refusal
from app.sensors import service as sensors
from app.sessions.models import Session, SessionEvent
from app.settings import ROOT
from tests.conftest import STAFF
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

DOC = ROOT / "docs" / "client.md"


def the_example(doc: Path = DOC, *, marker: str = "A scripted Wizard") -> str:
    """The python block of the section headed `marker`."""
    section = doc.read_text().split(f"## {marker}", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"```python\n(.*?)```", section, flags=re.DOTALL)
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


async def test_the_scripted_study_in_docs_client_md_runs_as_written(
    database_url: str,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
):
    """Issue 34: enrol three, pair a kiosk, a session each, download the bundle."""
    code = the_example(marker="A whole scripted study")
    async with running_server(database_url) as server:
        email, password = STAFF[Role.ADMIN]
        monkeypatch.setenv("INSITU_URL", server.url)
        monkeypatch.setenv("INSITU_EMAIL", email)
        monkeypatch.setenv("INSITU_PASSWORD", password)
        monkeypatch.setenv("INSITU_OUT", str(tmp_path))
        study = asyncio.ensure_future(asyncio.to_thread(exec, code, {"__name__": "study"}))
        await keep_time(server, study, limit_steps=8000)
        await study  # raises whatever the script raised
    printed = capsys.readouterr().out
    assert [line.split()[0] for line in printed.splitlines()[:3]] == ["P1", "P2", "P3"]
    assert printed.splitlines()[3] == f"wrote {tmp_path / 'pilot.zip'}"
    with zipfile.ZipFile(tmp_path / "pilot.zip") as bundle:
        sessions = list(csv.DictReader(io.StringIO(bundle.read("sessions.csv").decode())))
        recordings = [n for n in bundle.namelist() if n.startswith("recordings/")]
    assert [(s["participant_code"], s["status"], s["condition"]) for s in sessions] == [
        (code, "aborted", "supervised") for code in ("P1", "P2", "P3")
    ]
    assert {s["end_reason"] for s in sessions} == {"the pilot's 30 s"}
    assert all(s["study_id"] == sessions[0]["study_id"] != "" for s in sessions)
    assert len(recordings) == 3


class TestTheLiveLoopEnds:
    """Issue 34, item 3: events() ends at session_ended; a missing session is an error; a
    script that leaves its loop early closes cleanly."""

    async def test_events_end_when_someone_else_stops_the_session(self, database_url: str):
        async with running_server(database_url) as server:
            pid = await make_participant(server, await server.token(Role.INSTRUCTOR))
            wizard, other = AsyncClient(server.url), AsyncClient(server.url)
            for client in (wizard, other):
                await client.login(*STAFF[Role.INSTRUCTOR])
            sid = (await wizard.start(pid))["session_id"]
            seen: list[dict] = []
            done: asyncio.Future[None] = asyncio.get_running_loop().create_future()
            clock = asyncio.ensure_future(keep_time(server, done))

            async def watch() -> None:
                stopped = False
                async for event in wizard.events(sid):  # the Wizard only watches
                    seen.append(event)
                    if event["type"] == "state" and event["elapsed_s"] >= 5 and not stopped:
                        await other.stop(sid, reason="someone else stopped it")
                        stopped = True

            async with asyncio.timeout(30):  # on main: for ever
                await watch()
            done.set_result(None)
            await clock
            assert seen[-1]["type"] == "session_ended"
            assert seen[-1]["reason"] == "someone else stopped it"
            assert isinstance(seen[-1]["at"], datetime) and seen[-1]["at"].tzinfo is not None
            with pytest.raises(NotFound):  # on main: {"replayed": 0}, then nothing for ever
                async with asyncio.timeout(10):
                    async for _ in wizard.events(sid + 1000):
                        pass
            with pytest.raises(NotFound) as refused:  # one type per code: it has ended
                await wizard.answer(sid, "no-such-suggestion", "accept")
            assert isinstance(refused.value, CommandError) and refused.value.code == "not_found"
            assert type(refusal("unknown_suggestion", "not pending")) is UnknownSuggestion
            assert type(refusal("no_such_code", "from a newer server")) is CommandError
            for client in (wizard, other):
                await client.close()

    async def test_leaving_the_loop_early_then_closing_reports_nothing(self, database_url: str):
        loop = asyncio.get_running_loop()
        reported: list[dict] = []
        loop.set_exception_handler(lambda _loop, context: reported.append(context))
        async with running_server(database_url) as server:
            pid = await make_participant(server, await server.token(Role.INSTRUCTOR))
            client = AsyncClient(server.url)
            await client.login(*STAFF[Role.INSTRUCTOR])
            sid = (await client.start(pid))["session_id"]
            await server.advance(2)
            async for _event in client.events(sid):
                break  # the script has what it wanted, and closes at once
            await client.close()
            gc.collect()
            await asyncio.sleep(0.1)
        loop.set_exception_handler(None)
        assert [c.get("message") for c in reported] == []
