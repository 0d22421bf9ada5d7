"""A write whose caller was cancelled or failed is settled before the next is numbered.

The watchdog cancels a stuck loop while its batch is in the group writer's queue: the batch
still lands. On 43614ac the log kept counting that batch as unwritten, so after the restart
every later batch skipped its seqs (a gap each tablet read as lost events: issue 35's sweep lost
3 and 6 at 400 and 500 sessions) and its events were never published."""

from __future__ import annotations

import asyncio
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import pytest
from sqlalchemy import select

from app.db import create_engine, group_commit
from app.realtime.hub import Hub
from app.sessions.log import EventLog, channel
from app.sessions.models import SessionEvent
from tests.sessions.test_event_log_times import ended_session

AT = datetime(2026, 1, 5, 9, tzinfo=UTC)


class Tablet:
    def __init__(self) -> None:
        self.seqs: list[int] = []

    def push(self, channel: str, message: dict[str, Any]) -> None:
        self.seqs.append(message["seq"])


async def stored_seqs(database_url: str, sid: int) -> list[int]:
    database = create_engine(database_url)
    async with database.connect() as connection:
        rows = await connection.scalars(
            select(SessionEvent.seq)
            .where(SessionEvent.session_id == sid, SessionEvent.seq > 1000)
            .order_by(SessionEvent.seq)
        )
        seqs = list(rows)
    await database.dispose()
    return seqs


def state(t: int) -> list[tuple[str, dict[str, Any], tuple[()]]]:
    return [("state", {"t": t}, ()), ("subtitle", {"t": t}, ())]


@dataclass
class Stalled:
    """A session's log whose batch (1001, 1002) waits behind a stalled group writer, and whose
    caller the watchdog has cancelled: `release` lets the writer go on."""

    sid: int
    database: Any
    tablet: Tablet
    log: EventLog
    gate: asyncio.Event
    ahead: asyncio.Task[Any]

    async def release(self) -> None:
        self.gate.set()
        await self.ahead

    async def write_on(self) -> None:
        """The restarted loop: settle, two batches more, and the database let go."""
        await self.log.resync()
        for t in (1, 2):
            await self.log.commit(state(t), at=AT, feature_schema_version=1)
        await self.database.dispose()


async def cancelled_behind_a_stalled_writer(database_url: str) -> Stalled:
    sid = await ended_session(database_url)
    database = create_engine(database_url)
    hub, tablet = Hub(), Tablet()
    hub.subscribe(channel(sid), tablet)
    log = EventLog(database, hub, sid, seq=1000)
    writer, gate = group_commit(database), asyncio.Event()

    async def busy(connection: Any) -> None:  # the shared writer busy with others' work
        await gate.wait()

    ahead = asyncio.create_task(writer.run(busy))
    await asyncio.sleep(0.05)
    stuck = asyncio.create_task(log.commit(state(0), at=AT, feature_schema_version=1))
    await asyncio.sleep(0.05)
    stuck.cancel()  # the watchdog ends the stuck loop: its batch (1001, 1002) is still queued
    with pytest.raises(asyncio.CancelledError):
        await stuck
    return Stalled(sid, database, tablet, log, gate, ahead)


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_a_cancelled_write_that_lands_is_counted_and_published(database_url: str) -> None:
    stalled = await cancelled_behind_a_stalled_writer(database_url)
    await stalled.release()
    await stalled.write_on()
    # 43614ac stored 1001, 1002, 1005, 1006, 1009, 1010: the cancelled batch counted twice
    assert await stored_seqs(database_url, stalled.sid) == [1001, 1002, 1003, 1004, 1005, 1006]
    # 43614ac published [1005, 1006, 1009, 1010]
    assert stalled.tablet.seqs == [1001, 1002, 1003, 1004, 1005, 1006]
    assert stalled.log.seq == 1006


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_a_failed_write_gives_its_seqs_back(
    database_url: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    sid = await ended_session(database_url)
    database = create_engine(database_url)
    hub, tablet = Hub(), Tablet()
    hub.subscribe(channel(sid), tablet)
    log = EventLog(database, hub, sid, seq=1000)
    writer = group_commit(database)
    real, failures = writer.run_many, [ConnectionAbortedError("the database writer stopped")]

    async def failing_once(works: Any) -> list[Any]:
        if failures:
            raise failures.pop()
        return await real(works)

    monkeypatch.setattr(writer, "run_many", failing_once)
    with pytest.raises(ConnectionAbortedError):
        await log.commit(state(0), at=AT, feature_schema_version=1)
    await log.commit(state(1), at=AT, feature_schema_version=1)
    await log.commit(state(2), at=AT, feature_schema_version=1)
    await database.dispose()
    assert await stored_seqs(database_url, sid) == [1001, 1002, 1003, 1004]  # 43614ac: a gap
    assert tablet.seqs == [1001, 1002, 1003, 1004]
    assert log.seq == 1004
