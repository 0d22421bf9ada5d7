"""A held event keeps its own tick's time (issue 34, item 2): a headless run batches state-only
ticks (`flush_every`, 120 in `insitu simulate`), and each was stamped with the flush's time."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import pytest
from sqlalchemy import select

from app.auth.models import Role
from app.db import create_engine, group_commit
from app.learning.models import TrainingInstance
from app.learning.rewards import TrainingExample
from app.realtime.hub import Hub
from app.sessions.log import EventLog
from app.sessions.models import SessionEvent
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant


async def ended_session(database_url: str) -> int:
    """A session started and stopped on a server that has gone: its log is the test's alone."""
    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.stop", session_id=sid)
    return int(sid)


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_batched_ticks_are_stamped_each_with_its_own_time(database_url: str) -> None:
    sid = await ended_session(database_url)
    database = create_engine(database_url)
    log = EventLog(database, Hub(), sid, seq=1000, flush_every=4)  # nobody subscribed
    start = datetime(2026, 1, 5, 9, tzinfo=UTC)
    example = TrainingExample(learner="style", label="positive", reward=1, state=(0.5,) * 20)
    ticks = [  # three state-only ticks are held; the fourth teaches and flushes them all
        [("state", {"elapsed_s": 0.0}, ())],
        [("state", {"elapsed_s": 0.5}, ())],
        [("state", {"elapsed_s": 1.0}, ())],
        [("state", {"elapsed_s": 1.5}, ()), ("decision", {"elapsed_s": 1.5}, (example,))],
    ]
    for events in ticks:
        at = start + timedelta(seconds=events[0][1]["elapsed_s"])
        await log.commit(events, at=at, feature_schema_version=1)
    async with database.connect() as connection:
        stored = (
            await connection.execute(
                select(SessionEvent.at, SessionEvent.payload, SessionEvent.id)
                .where(SessionEvent.session_id == sid, SessionEvent.seq > 1000)
                .order_by(SessionEvent.seq)
            )
        ).all()
        taught = (
            await connection.execute(
                select(TrainingInstance.created_at, TrainingInstance.event_id).where(
                    TrainingInstance.session_id == sid
                )
            )
        ).all()
    await database.dispose()
    assert len(stored) == 5
    for at, payload, _ in stored:  # on main: every one at 09:00:01.5, the flush's time
        assert at.replace(tzinfo=UTC) - start == timedelta(seconds=payload["elapsed_s"])
    ((created, event_id),) = taught
    assert event_id == stored[-1][2]
    assert created.replace(tzinfo=UTC) == start + timedelta(seconds=1.5)


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_batches_nobody_is_told_of_wait_and_go_in_as_if_written_one_by_one(
    database_url: str,
) -> None:
    # Issue 32 item 6. flush_every=8, nobody subscribed. Tick 1 is state-only (held); ticks 2
    # and 3 teach and tell nobody (telling=False): each is cut as the batch it would have been,
    # A = {1001 state, 1002 state, 1003 quiet_tick}, B = {1004 state, 1005 decision}, and
    # nothing is written yet. Tick 4 says a robot command follows (telling): A, B and
    # C = {1006 state, 1007 subtitle} go in, in one transaction. Each batch's taught events
    # come first (EventWrite.rows), so by id: 1003, 1001, 1002 | 1005, 1004 | 1006, 1007,
    # exactly as three commits would have numbered them.
    sid = await ended_session(database_url)
    database = create_engine(database_url)
    log = EventLog(database, Hub(), sid, seq=1000, flush_every=8)
    start = datetime(2026, 1, 5, 9, tzinfo=UTC)
    quiet = TrainingExample(learner="action_type", label="quiet", reward=0, state=(0.5,) * 20)
    praise = TrainingExample(learner="style", label="positive", reward=1, state=(0.5,) * 20)
    ticks = [
        ([("state", {"t": 0}, ())], False),
        ([("state", {"t": 1}, ()), ("quiet_tick", {"t": 1}, (quiet,))], False),
        ([("state", {"t": 2}, ()), ("decision", {"t": 2}, (praise,))], False),
        ([("state", {"t": 3}, ()), ("subtitle", {"t": 3}, ())], True),
    ]

    async def stored() -> list[tuple[int, str, int]]:
        async with database.connect() as connection:
            rows = await connection.execute(
                select(SessionEvent.seq, SessionEvent.type, SessionEvent.id)
                .where(SessionEvent.session_id == sid, SessionEvent.seq > 1000)
                .order_by(SessionEvent.id)
            )
            return [tuple(r) for r in rows.all()]

    writer = group_commit(database)
    for n, (events, telling) in enumerate(ticks):
        groups = writer.groups
        await log.commit(
            events, at=start + timedelta(seconds=n), feature_schema_version=1, telling=telling
        )
        if not telling:
            assert await stored() == [] and log.seq == 1000  # seq: the newest committed
    assert writer.groups == groups + 1  # A, B and C in one transaction
    rows = await stored()
    assert [seq for seq, _, _ in rows] == [1003, 1001, 1002, 1005, 1004, 1006, 1007]
    assert log.seq == 1007
    ids = {seq: event_id for seq, _, event_id in rows}
    async with database.connect() as connection:
        taught = (
            await connection.execute(
                select(TrainingInstance.label, TrainingInstance.event_id)
                .where(TrainingInstance.session_id == sid)
                .order_by(TrainingInstance.id)
            )
        ).all()
    await database.dispose()
    assert [tuple(t) for t in taught] == [("quiet", ids[1003]), ("positive", ids[1005])]


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_batches_that_wait_are_written_within_flush_every_ticks(database_url: str) -> None:
    # flush_every=3: two cut batches wait; the third commit since the last write writes them.
    sid = await ended_session(database_url)
    database = create_engine(database_url)
    log = EventLog(database, Hub(), sid, seq=1000, flush_every=3)
    at = datetime(2026, 1, 5, 9, tzinfo=UTC)
    seqs = []
    for n in range(3):
        events = [("segment_started", {"n": n}, ())]
        await log.commit(events, at=at, feature_schema_version=1, telling=False)
        seqs.append(log.seq)
    await database.dispose()
    assert seqs == [1000, 1000, 1003]
