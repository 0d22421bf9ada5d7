"""Two server processes' worth of apps on one PostgreSQL and one Redis: a tablet on one sees a
session that runs on the other, in the same order, and is replayed the same on reconnect."""

from __future__ import annotations

import asyncio
import os
import time
import uuid
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

import pytest

from app.auth.models import Role
from app.realtime import redis_hub
from tests.sessions.live import CommandFailed, Server, running_server
from tests.sessions.test_session_protocol import make_participant

REDIS = "redis://127.0.0.1:6379/0"


async def redis_or_skip() -> None:
    """CI has Redis at 127.0.0.1:6379 and must use it; elsewhere a missing Redis skips."""
    import redis.asyncio as redis

    client = redis.from_url(REDIS)
    try:
        await client.ping()
    except (OSError, redis.ConnectionError) as error:
        if os.environ.get("CI") == "true":
            raise AssertionError(f"CI needs Redis at {REDIS}: {error}") from error
        pytest.skip(f"no Redis at {REDIS}")
    finally:
        await client.aclose()


@asynccontextmanager
async def two_servers(database_url: str) -> AsyncIterator[tuple[Server, Server]]:
    """Two server processes' worth of apps on one database and one Redis, under a key prefix
    of their own (Redis is shared by every test)."""
    await redis_or_skip()
    shared = {"redis_url": REDIS, "redis_prefix": f"insitu-test-{uuid.uuid4().hex[:8]}"}
    async with (
        running_server(database_url, **shared) as a,
        running_server(database_url, **shared) as b,
    ):
        yield a, b


@pytest.mark.parametrize("backend", ["postgres"], indirect=True)
async def test_a_tablet_on_another_process_sees_the_session(database_url: str) -> None:
    async with two_servers(database_url) as (a, b):
        token = await a.token(Role.INSTRUCTOR)
        pid = await make_participant(a, token)
        async with (
            a.client(kiosk=True) as kiosk,
            a.client(token=token) as near,
            b.client(token=token) as far,
        ):
            sid = (await kiosk.call("session.start", participant_id=pid))["session_id"]
            await near.call("session.subscribe", session_id=sid, after_seq=0)
            await far.call("session.subscribe", session_id=sid, after_seq=0)
            for _ in range(3):
                await a.advance(10)
                await near.call(
                    "action.initiate", session_id=sid, action_type="time", style="positive"
                )
            await a.advance(2)
            last = max(near.seqs())
            await far.wait(lambda: far.seqs() and max(far.seqs()) >= last)
            assert far.seqs()[: len(near.seqs())] == near.seqs()  # one order, every event once
            assert [m["event"]["type"] for m in far.events][:20] == [
                m["event"]["type"] for m in near.events
            ][:20]
            assert sid not in b.app.state.engine.live  # b only relays: a runs the session

            # A command sent to b reaches a, which runs the session, and its answer comes back.
            await far.call(
                "action.initiate", session_id=sid, action_type="reward", style="positive"
            )
            await near.wait(lambda: any(d["action_type"] == "reward" for d in near.of("decision")))
            with pytest.raises(CommandFailed) as nowhere:
                await far.call("session.stop", session_id=sid + 1000)
            assert nowhere.value.code == "not_found"  # no process runs it
            await a.advance(1)
        async with b.client(token=token) as again:  # reconnecting to b: replay from the log
            await again.call("session.subscribe", session_id=sid, after_seq=last - 5)
            await again.wait(lambda: len(again.seqs()) >= 5)
            assert again.seqs()[:5] == list(range(last - 4, last + 1))


@pytest.mark.slow  # real time: the owner holds the stop past the 2 s a claim may take
@pytest.mark.parametrize("backend", ["postgres"], indirect=True)
async def test_a_relayed_command_is_answered_once_with_its_outcome_however_long(
    database_url: str,
) -> None:
    """Issue 31, row 6: a stop relayed to a busy owner was applied but answered `not_found`
    (its answer came after the asker's 2 s and was dropped)."""
    async with two_servers(database_url) as (a, b):
        token = await a.token(Role.INSTRUCTOR)
        pid = await make_participant(a, token)
        async with a.client(kiosk=True) as kiosk, b.client(token=token) as far:
            sid = (await kiosk.call("session.start", participant_id=pid))["session_id"]
            await a.advance(1)
            runner = a.app.state.engine.live[sid]
            held_s = redis_hub.CLAIM_S + 1.0
            async with runner.lock:  # a busy owner: its tick's commit holds the session
                asked = time.monotonic()
                stop = asyncio.create_task(
                    far.call("session.stop", session_id=sid, reason="done for today")
                )
                await asyncio.sleep(held_s)
                assert not stop.done()  # no early `not_found`: a claimed command waits
            assert await stop is None  # applied, and said so
            assert time.monotonic() - asked >= held_s
            assert runner.done.is_set() and sid not in a.app.state.engine.live
            await asyncio.sleep(0.5)  # time for any second answer to arrive
            assert [m["id"] for m in far.answers].count(far._next - 1) == 1

            # Ended, it runs nowhere: nobody claims the next stop, which is `not_found`.
            asked = time.monotonic()
            with pytest.raises(CommandFailed) as again:
                await far.call("session.stop", session_id=sid)
            assert again.value.code == "not_found"
            assert time.monotonic() - asked >= redis_hub.CLAIM_S  # nobody claims it now
