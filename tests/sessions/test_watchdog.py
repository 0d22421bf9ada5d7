"""The watchdog (issue 22): a stalled or crashed loop is told, logged, counted and mended."""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

import httpx
import pytest

from app.auth.models import Role
from app.sessions import watchdog
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant


def alerts(tablet, kind: str) -> list[dict]:
    return [m for m in tablet.other if m.get("type") == "alert" and m["alert"] == kind]


def ticks(tablet, session_id: int) -> int:
    return sum(1 for e in tablet.of("state") if e["session_id"] == session_id)


@asynccontextmanager
async def watched_session(database_url: str, *, warm_up_s: float) -> AsyncIterator[tuple]:
    """A server, a tablet watching one live session, and that session's runner."""
    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=sid)
            await server.advance(warm_up_s)
            yield server, tablet, sid, server.app.state.engine.live[sid]


async def readyz(server) -> httpx.Response:
    async with httpx.AsyncClient(base_url=server.url) as http:
        return await http.get("/readyz")


async def test_a_crashed_loop_is_reported_and_restarted_at_once(
    database_url: str, caplog: pytest.LogCaptureFixture
):
    async with watched_session(database_url, warm_up_s=2) as (server, tablet, sid, runner):
        healthy = runner._tick

        def boom():
            runner._tick = healthy  # fails once, as the empty-block decision did
            raise ValueError("zero-size array")

        runner._tick = boom
        with caplog.at_level(logging.ERROR, logger="insitu.watchdog"):
            await server.advance(1.5)
        assert alerts(tablet, "session_stalled")[0]["session_id"] == sid
        restarted = await tablet.wait(lambda: tablet.of("loop_restarted"))
        assert restarted[0]["cause"] == "ValueError"  # the kind, not the message
        assert restarted[0]["restarts"] == 1
        assert "zero-size array" in caplog.text  # the traceback is in the log
        before = ticks(tablet, sid)
        await server.advance(5)
        await tablet.wait(lambda: ticks(tablet, sid) >= before + 8)
        assert alerts(tablet, "session_recovered")
        seqs = [m["seq"] for m in tablet.events]
        assert seqs == sorted(set(seqs))  # every seq once, in order
        assert (await readyz(server)).status_code == 200


async def test_a_stuck_loop_is_counted_in_readyz_and_restarted_after_a_while(database_url: str):
    async with watched_session(database_url, warm_up_s=2) as (server, tablet, sid, runner):
        healthy = runner.commit

        async def stuck(batch):
            runner.commit = healthy
            await server.clock.sleep(10**6)  # waits on something that never comes

        runner.commit = stuck
        await server.advance(watchdog.STALL_S + 1)
        assert alerts(tablet, "session_stalled")
        ready = await readyz(server)
        assert ready.status_code == 503
        assert ready.json()["stalled_sessions"] == [sid]
        assert not tablet.of("loop_restarted")  # it gets a while to come back by itself

        await server.advance(watchdog.RESTART_AFTER_S - watchdog.STALL_S + 1)
        restarted = await tablet.wait(lambda: tablet.of("loop_restarted"))
        assert restarted[0]["cause"] == "stuck"
        before = ticks(tablet, sid)
        await server.advance(3)
        await tablet.wait(lambda: ticks(tablet, sid) >= before + 4)
        assert (await readyz(server)).status_code == 200
        # Commands take the lock the stuck loop held: it was let go when it was cancelled.
        await tablet.call("pre.answer", session_id=sid, answer="good")


async def test_a_loop_that_keeps_crashing_is_ended_with_the_reason(database_url: str):
    async with watched_session(database_url, warm_up_s=1) as (server, tablet, sid, runner):

        def boom():
            raise RuntimeError("always")

        runner._tick = boom
        await server.advance(10)
        ended = await tablet.wait(lambda: tablet.of("session_ended"))
        assert ended[0]["status"] == "aborted"
        assert "ended by the watchdog" in ended[0]["reason"]
        assert len(tablet.of("loop_restarted")) == watchdog.MAX_RESTARTS
        assert sid not in server.app.state.engine.live
        assert (await readyz(server)).status_code == 200


async def test_a_background_task_that_fails_says_so(caplog: pytest.LogCaptureFixture):
    import asyncio

    from app.kit.tasks import never_silent

    async def fails() -> None:
        raise RuntimeError("lease keeping broke")

    task = asyncio.create_task(fails(), name="leases")
    task.add_done_callback(never_silent)
    with caplog.at_level(logging.ERROR, logger="insitu"):
        await asyncio.gather(task, return_exceptions=True)
        await asyncio.sleep(0)
    assert "background task leases failed" in caplog.text
    assert "lease keeping broke" in caplog.text
