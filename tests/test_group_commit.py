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
from tests.sessions.test_event_log_times import ended_session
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
    sid = await ended_session(database_url)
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


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_event_logs_of_a_group_go_in_one_insert_and_instances_find_their_events(
    database_url: str,
) -> None:
    """Issue 24: neighbouring sessions' batches run as one statement per table; each training
    instance still points at the event that taught it, and each caller gets its own rows."""
    from datetime import UTC, datetime

    from sqlalchemy import event as sql_event

    from app.learning.models import TrainingInstance
    from app.learning.rewards import TrainingExample
    from app.sessions.log import EventWrite

    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        sids = []
        async with server.client(token=token) as tablet:
            for n in range(3):
                pid = await make_participant(server, token, code=f"G{n:02d}")
                sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
                await tablet.call("session.stop", session_id=sid)
                sids.append(sid)
    database = create_engine(database_url)
    writer = GroupCommit(database)
    at = datetime(2026, 1, 5, tzinfo=UTC)

    def example(label: str) -> TrainingExample:
        return TrainingExample(learner="style", label=label, reward=1, state=(0.5,) * 20)

    pieces = [
        EventWrite(
            session_id=sid,
            first=1000,
            at=at,
            events=(
                ("note", {"n": 0}, ()),
                ("taught", {"n": 1}, (example(f"s{sid}a"), example(f"s{sid}b"))),
                ("note", {"n": 2}, ()),
                ("taught", {"n": 3}, (example(f"s{sid}c"),)),
            ),
            feature_schema_version=1,
        )
        for sid in sids
    ]
    inserts: list[str] = []

    def seen(conn, cursor, statement, parameters, context, executemany) -> None:  # type: ignore[no-untyped-def]
        if statement.lstrip().upper().startswith("INSERT"):
            inserts.append(statement.split("(")[0])

    # On a SQLite file the group is written by the writer's own thread and connection.
    thread = writer._thread
    assert (thread is not None) is (database.dialect.name == "sqlite")
    target = database.sync_engine if thread is None else thread.engine
    sql_event.listen(target, "before_cursor_execute", seen)
    groups = writer.groups
    answers = await asyncio.gather(*(writer.run(p) for p in pieces))
    sql_event.remove(target, "before_cursor_execute", seen)
    assert writer.groups == groups + 1
    assert len(inserts) == 2  # the events of all three sessions, then all their instances
    for sid, rows in zip(sids, answers, strict=True):
        assert [(r["session_id"], r["seq"], r["type"]) for r in rows] == [
            (sid, 1000, "note"),
            (sid, 1001, "taught"),
            (sid, 1002, "note"),
            (sid, 1003, "taught"),
        ]
    async with database.connect() as connection:
        found = await connection.execute(
            select(TrainingInstance.label, SessionEvent.session_id, SessionEvent.seq)
            .join(SessionEvent, SessionEvent.id == TrainingInstance.event_id)
            .where(SessionEvent.seq >= 1000)
        )
        taught = sorted(found.all())
    assert taught == sorted(
        (f"s{sid}{label}", sid, seq)
        for sid in sids
        for label, seq in (("a", 1001), ("b", 1001), ("c", 1003))
    )
    await database.dispose()


async def test_turns_alternate_the_group_writer_and_the_other_writers() -> None:
    """Issue 24: on SQLite this process's other write transactions take turns with the group
    writer instead of polling SQLite's lock; an other waits for at most one group, and the
    writer for at most one other."""
    from app.db import Turns

    turns = Turns()
    order: list[str] = []
    others_waiting = asyncio.Event()  # group 0 writes until both others wait for their turn

    async def group(n: int) -> None:
        async with turns.writer():
            order.append(f"group {n} begins")
            await others_waiting.wait()
            await asyncio.sleep(0)
            order.append(f"group {n} ends")

    async def other(name: str) -> None:
        async with turns.other():
            order.append(f"{name} begins")
            await asyncio.sleep(0)
            order.append(f"{name} ends")

    async def writer() -> None:  # a writer that always has work, as under load
        for n in range(3):
            await group(n)

    first = asyncio.create_task(writer())
    for _ in range(3):  # turns of the loop, no clock: a loaded machine cannot reorder it
        await asyncio.sleep(0)
    assert order == ["group 0 begins"]
    others = [asyncio.create_task(other("start A")), asyncio.create_task(other("start B"))]
    for _ in range(3):
        await asyncio.sleep(0)  # each other has asked for its turn and waits
    assert order == ["group 0 begins"]
    others_waiting.set()
    await asyncio.gather(first, *others)
    assert order == [
        "group 0 begins",
        "group 0 ends",
        "start A begins",
        "start A ends",
        "group 1 begins",
        "group 1 ends",
        "start B begins",
        "start B ends",
        "group 2 begins",
        "group 2 ends",
    ]
    # Nobody ever writes at the same time as anybody else.
    depth = 0
    for step in order:
        depth += 1 if step.endswith("begins") else -1
        assert depth in (0, 1)


@pytest.mark.parametrize("backend", ["postgres"], indirect=True)
async def test_turns_are_only_taken_on_sqlite(database_url: str) -> None:
    database = create_engine(database_url)
    writer = GroupCommit(database)
    async with writer.turns.other():
        # PostgreSQL locks rows, not the database: the group writer need not wait.
        assert await asyncio.wait_for(writer.run(_one), 5) == 1
    await database.dispose()


async def _one(connection) -> int:  # type: ignore[no-untyped-def]
    return 1
