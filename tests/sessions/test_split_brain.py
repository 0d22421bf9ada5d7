"""A takeover is safe when the old owner only stalled (issue 31, row 6's bench under load).

Two server processes' apps on one database and one Redis, each on its own simulated clock. A
runs a session; A's database writer stalls (a piece of other work holds it) with a command's
batch queued behind it; B's clock runs past the lease and B takes the session over. On 66fa056
A's batch then landed on the seqs B was writing: `UniqueViolation` on (session_id, seq), the
command answered `internal_error`, and A's loop carried on beside B's (71 such violations in one
200-session bench). Now A's write is refused by the lease's epoch in its own transaction, A lets
go of the session, and the command is relayed to B, which applies it once."""

from __future__ import annotations

import asyncio
from typing import Any

import pytest
from sqlalchemy import select

from app.auth.models import Role
from app.db import create_engine, group_commit
from app.sessions import leases
from app.sessions.models import SessionEvent, SessionLease
from tests.sessions.live import Server
from tests.sessions.test_session_protocol import make_participant
from tests.test_redis_hub import two_servers


async def stored(database_url: str, sid: int) -> tuple[list[tuple[int, str, Any]], Any]:
    database = create_engine(database_url)
    async with database.connect() as connection:
        events = (
            await connection.execute(
                select(SessionEvent.seq, SessionEvent.type, SessionEvent.payload)
                .where(SessionEvent.session_id == sid)
                .order_by(SessionEvent.seq)
            )
        ).all()
        lease = (
            await connection.execute(
                select(SessionLease.owner, SessionLease.epoch).where(SessionLease.session_id == sid)
            )
        ).one()
    await database.dispose()
    return [tuple(e) for e in events], lease


def stall_writer(server: Server) -> tuple[asyncio.Event, asyncio.Task[Any]]:
    """Hold the server's group writer with a piece of work that waits for the gate."""
    gate = asyncio.Event()

    async def busy(connection: Any) -> None:
        await gate.wait()

    writer = group_commit(server.app.state.engine.database)
    return gate, asyncio.create_task(writer.run(busy))


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_a_stalled_owner_whose_session_was_taken_over_writes_nothing_more(
    database_url: str,
) -> None:
    async with two_servers(database_url) as (a, b):
        token = await a.token(Role.INSTRUCTOR)
        pid = await make_participant(a, token)
        async with a.client(kiosk=True) as kiosk, a.client(token=token) as tablet:
            sid = (await kiosk.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=sid, after_seq=0)
            await a.advance(2)  # A's keeper renewed at A's 1 s and 2 s: the lease ends at 7 s
            gate, ahead = stall_writer(a)
            await asyncio.sleep(0.05)
            # The instructor initiates an action on A: its batch waits behind the stall.
            initiated = asyncio.create_task(
                tablet.call("action.initiate", session_id=sid, action_type="time", style="positive")
            )
            await asyncio.sleep(0.2)
            assert not initiated.done()
            await b.advance(leases.LEASE_S + 4)  # B's 9 s: A's lease lapsed at 7 s, B takes it
            assert sid in b.app.state.engine.live
            gate.set()  # A's writer comes back: its queued batch is written, or refused
            await ahead
            assert await initiated is None  # 66fa056: internal_error (UniqueViolation)
            assert sid not in a.app.state.engine.live  # A let go of the session
            await b.advance(2)
            await a.advance(2)  # A's loop and keeper wake: nothing more from A
            await b.advance(1)
            log, (owner, epoch) = await stored(database_url, sid)
    seqs = [seq for seq, _, _ in log]
    assert seqs == list(range(1, len(seqs) + 1))  # unique and gapless
    kinds = [kind for _, kind, _ in log]
    assert kinds.count("session_started") == 1 and kinds.count("session_resumed") == 1
    resumed = kinds.index("session_resumed")
    # The initiate was applied once, by B, after it resumed; A wrote nothing after the take.
    decisions = [i for i, (_, kind, p) in enumerate(log) if kind == "decision"]
    assert len(decisions) == 1 and decisions[0] > resumed
    assert log[resumed][2]["after_seq"] == resumed  # B carried on after A's last durable seq
    assert log[resumed][2]["owner"] == owner == b.app.state.engine.owner
    assert epoch == 2  # A's claim was the first, B's take the second


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_a_write_with_a_lease_taken_over_is_refused_in_its_own_transaction(
    database_url: str,
) -> None:
    """The fence alone: a batch written with epoch 1 after the lease went to epoch 2 is not
    stored, nobody is told of it, and the log refuses everything after it."""
    from app.realtime.hub import Hub
    from app.sessions.log import EventLog, channel
    from tests.sessions.test_event_log_cancelled import AT, Tablet, state, stored_seqs
    from tests.sessions.test_event_log_times import ended_session

    sid = await ended_session(database_url)
    database = create_engine(database_url)
    async with database.begin() as connection:
        await connection.execute(
            SessionLease.__table__.insert().values(
                session_id=sid, owner="a", expires_at=AT, epoch=1
            )
        )
    hub, tablet = Hub(), Tablet()
    hub.subscribe(channel(sid), tablet)
    log = EventLog(database, hub, sid, seq=1000, lease=leases.Lease("a", 1))
    await log.commit(state(0), at=AT, feature_schema_version=1)  # 1001, 1002: still A's
    async with database.begin() as connection:  # B takes the lapsed lease
        await connection.execute(
            SessionLease.__table__.update()
            .where(SessionLease.session_id == sid)
            .values(owner="b", epoch=SessionLease.epoch + 1)
        )
    with pytest.raises(leases.LeaseLost) as lost:
        await log.commit(state(1), at=AT, feature_schema_version=1)
    assert lost.value.code == "not_found"  # relayed by the registry to whoever runs it now
    with pytest.raises(leases.LeaseLost):  # and nothing after it either
        await log.commit(state(2), at=AT, feature_schema_version=1)
    await database.dispose()
    assert await stored_seqs(database_url, sid) == [1001, 1002]
    assert tablet.seqs == [1001, 1002]
    assert log.seq == 1002 and log.lost
