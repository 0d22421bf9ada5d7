"""The shared writer: many sessions' batches in one transaction, one bad batch costing no other."""

from __future__ import annotations

import asyncio

import pytest
from sqlalchemy import func, insert, select
from sqlalchemy.exc import IntegrityError

from app.auth.models import Role
from app.db import GroupCommit, create_engine
from app.sessions.models import SessionEvent
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant


def event(session_id: int, seq: int) -> dict[str, object]:
    from datetime import UTC, datetime

    return {
        "session_id": session_id,
        "seq": seq,
        "at": datetime(2026, 1, 5, tzinfo=UTC),
        "type": "note",
        "payload": {"n": seq},
    }


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_batches_share_a_transaction_and_a_bad_one_fails_alone(database_url: str) -> None:
    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.stop", session_id=sid)
    database = create_engine(database_url)
    writer = GroupCommit(database)

    def batch(seqs: list[int]):
        async def write(connection):
            await connection.execute(insert(SessionEvent), [event(sid, s) for s in seqs])
            return seqs

        return write

    base = 1000
    good = [batch([base + 1, base + 2]), batch([base + 3])]
    clash = batch([base + 1])  # the same (session, seq) as the first batch: a unique violation
    results = await asyncio.gather(
        writer.run(good[0]), writer.run(clash), writer.run(good[1]), return_exceptions=True
    )
    assert results[0] == [base + 1, base + 2]
    assert isinstance(results[1], IntegrityError)
    assert results[2] == [base + 3]
    async with database.connect() as connection:
        stored = await connection.scalar(
            select(func.count()).where(SessionEvent.session_id == sid, SessionEvent.seq > base)
        )
    assert stored == 3  # both good batches committed, the clash alone refused

    # Ten batches queued together go in one transaction.
    groups = writer.groups
    await asyncio.gather(*(writer.run(batch([base + 10 + n])) for n in range(10)))
    assert writer.groups == groups + 1
    await database.dispose()


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_a_writer_that_is_cancelled_answers_everyone_waiting(database_url: str) -> None:
    database = create_engine(database_url)
    writer = GroupCommit(database)
    entered = asyncio.Event()

    async def slow(connection):
        entered.set()
        await asyncio.sleep(60)

    async def quick(connection):
        return 1

    first = asyncio.create_task(writer.run(slow))
    await entered.wait()
    second = asyncio.create_task(writer.run(quick))  # queued behind the stuck piece
    await asyncio.sleep(0)
    assert writer.age_s() > 0
    assert writer._task is not None
    writer._task.cancel()  # the shutdown, or anything that ends the writer mid-group
    for waiting in (first, second):
        with pytest.raises((asyncio.CancelledError, ConnectionAbortedError)):
            async with asyncio.timeout(5):  # before the fix: for ever
                await waiting
    assert writer.age_s() == 0.0
    assert await writer.run(quick) == 1  # the next piece starts a new writer
    await database.dispose()
