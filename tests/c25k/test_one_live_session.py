"""Issue 17, item 5: a participant is in at most one live session, and the database holds it.

Each process checks its own live sessions in memory, but starts racing on ten sockets, or in two
server processes, pass those checks together; the partial unique index on
`session(participant_id) WHERE status IN ('pending', 'running')` lets one insert through and the
others answer `already_running`.
"""

from __future__ import annotations

import asyncio
from contextlib import AsyncExitStack

import pytest
from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError

from app.auth.models import Role
from app.sessions.kinds import Scenario, Status
from app.sessions.models import Session
from tests.sessions.live import CommandFailed, running_server
from tests.sessions.test_session_protocol import make_participant

STARTS = ("session.start", "nonogram.start", "companion.start")


async def _live(server, pid: int) -> int:
    async with server.app.state.sessionmaker() as db:
        count = await db.scalar(
            select(func.count())
            .select_from(Session)
            .where(Session.participant_id == pid, Session.status.in_(("pending", "running")))
        )
    return int(count or 0)


async def _race(clients, pid: int) -> list[str]:
    """Every client starts the participant at once (each scenario in turn); the outcomes."""

    async def one(i: int, client) -> str:
        try:
            await client.call(STARTS[i % len(STARTS)], participant_id=pid)
        except CommandFailed as error:
            return error.code
        return "started"

    return list(await asyncio.gather(*(one(i, c) for i, c in enumerate(clients))))


class TestOneLiveSessionPerParticipant:
    async def test_ten_kiosks_starting_one_participant_at_once_start_one_session(
        self, database_url: str
    ):
        async with running_server(database_url) as server, AsyncExitStack() as stack:
            token = await server.token(Role.INSTRUCTOR)
            pid = await make_participant(server, token)
            kiosks = [await stack.enter_async_context(server.client(kiosk=True)) for _ in range(10)]
            outcomes = await _race(kiosks, pid)
            assert outcomes.count("started") == 1
            assert set(outcomes) == {"started", "already_running"}
            assert await _live(server, pid) == 1

    async def test_two_server_processes_starting_one_participant_start_one_session(
        self, database_url: str
    ):
        async with (
            running_server(database_url) as first,
            running_server(database_url) as second,
            AsyncExitStack() as stack,
        ):
            token = await first.token(Role.INSTRUCTOR)
            pid = await make_participant(first, token)
            clients = [
                await stack.enter_async_context(server.client(kiosk=True))
                for server in (first, second)
                for _ in range(3)
            ]
            # Interleaved: each server's in-memory check sees nothing of the other's sessions.
            outcomes = await _race(clients[::2] + clients[1::2], pid)
            assert outcomes.count("started") == 1, outcomes
            assert set(outcomes) == {"started", "already_running"}
            assert await _live(first, pid) == 1

    async def test_the_index_refuses_a_second_live_row_and_allows_ended_ones(
        self, database_url: str
    ):
        async with running_server(database_url) as server:
            token = await server.token(Role.INSTRUCTOR)
            pid = await make_participant(server, token)

            def row(status: Status, scenario: Scenario = Scenario.NONOGRAM) -> Session:
                return Session(
                    participant_id=pid,
                    scenario=scenario.value,
                    condition="random",
                    status=status.value,
                )

            async with server.app.state.sessionmaker() as db, db.begin():
                db.add_all([row(Status.COMPLETED), row(Status.ABORTED), row(Status.RUNNING)])
            for status in (Status.PENDING, Status.RUNNING):
                with pytest.raises(IntegrityError):
                    async with server.app.state.sessionmaker() as db, db.begin():
                        db.add(row(status, Scenario.COMPANION))
            async with server.app.state.sessionmaker() as db, db.begin():
                db.add(row(Status.COMPLETED))  # ended sessions are as many as there were
            assert await _live(server, pid) == 1
