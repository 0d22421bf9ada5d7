"""A write whose settling was cancelled too is still settled (issue 31's bench under load).

The watchdog cancels a stuck loop while its batch waits for a stalled writer; the restarted loop
settles that write first, and if the writer is still stalled it is stuck there and cancelled
again. On 8171963 that second cancel cancelled the write and forgot it: its events landed (the
group writer still had them) but were never published, and their seqs stayed counted, so every
batch after it skipped that many: a gap before each (the two-process bench under load: 21
events lost in 3 sessions, `loop_restarted` after `loop_restarted`)."""

from __future__ import annotations

import asyncio
from typing import Any

import pytest

from app.db import create_engine, group_commit
from app.realtime.hub import Hub
from app.sessions.log import EventLog, channel
from tests.sessions.test_event_log_cancelled import AT, Tablet, state, stored_seqs
from tests.sessions.test_event_log_times import ended_session


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_a_restarted_loop_cancelled_while_it_settles_leaves_no_gap(database_url: str) -> None:
    sid = await ended_session(database_url)
    database = create_engine(database_url)
    hub, tablet = Hub(), Tablet()
    hub.subscribe(channel(sid), tablet)
    log = EventLog(database, hub, sid, seq=1000)
    writer, gate = group_commit(database), asyncio.Event()

    async def busy(connection: Any) -> None:  # the shared writer stalled on others' work
        await gate.wait()

    ahead = asyncio.create_task(writer.run(busy))
    await asyncio.sleep(0.05)
    stuck = asyncio.create_task(log.commit(state(0), at=AT, feature_schema_version=1))
    await asyncio.sleep(0.05)
    stuck.cancel()  # the first restart: the batch (1001, 1002) still queued
    with pytest.raises(asyncio.CancelledError):
        await stuck
    settling = asyncio.create_task(log.resync())  # the restarted loop waits for that batch
    await asyncio.sleep(0.05)
    settling.cancel()  # the second restart, the writer still stalled
    with pytest.raises(asyncio.CancelledError):
        await settling
    gate.set()
    await ahead
    await log.resync()  # the third loop
    for t in (1, 2):
        await log.commit(state(t), at=AT, feature_schema_version=1)
    await database.dispose()
    # 8171963 stored 1001, 1002, 1005, 1006, 1009, 1010 and published only the last four
    assert await stored_seqs(database_url, sid) == [1001, 1002, 1003, 1004, 1005, 1006]
    assert tablet.seqs == [1001, 1002, 1003, 1004, 1005, 1006]
    assert log.seq == 1006
