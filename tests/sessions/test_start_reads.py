"""Issue 35: a session's start and a subscription read only what they must.

The programme is seed data, read once with the learner: a start takes its run and segments from
the engine (the same ones the database holds), a subscription to a session live here does not
read the session's row to know it exists, and on SQLite a session that only read ends without a
trip to roll back nothing.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import aiosqlite
import pytest
from sqlalchemy import event, select, text
from sqlalchemy.ext.asyncio import AsyncEngine
from sqlalchemy.orm import selectinload

from app.auth.models import Role
from app.db import create_engine, create_sessionmaker
from app.kit.state import AppState
from app.programme.models import ProgrammeRun
from app.scenarios.c25k.live import _chosen
from app.sessions.keys import ENGINE
from tests.sessions.live import CommandFailed, running_server
from tests.sessions.test_session_protocol import make_participant


@contextmanager
def statements(database: AsyncEngine) -> Iterator[list[str]]:
    """The SQL the engine runs meanwhile, in order."""
    seen: list[str] = []

    def record(_conn: Any, _cursor: Any, statement: str, *_: Any) -> None:
        seen.append(statement)

    event.listen(database.sync_engine, "before_cursor_execute", record)
    try:
        yield seen
    finally:
        event.remove(database.sync_engine, "before_cursor_execute", record)


async def _segments_stored(server: Any, *, week: int, run: int) -> list[dict[str, Any]]:
    async with server.app.state.sessionmaker() as db:
        found = await db.scalar(
            select(ProgrammeRun)
            .options(selectinload(ProgrammeRun.segments))
            .where(ProgrammeRun.week == week, ProgrammeRun.run == run)
        )
        assert found is not None
        return [{"kind": s.kind, "seconds": s.seconds} for s in found.segments]


class TestStart:
    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_a_start_reads_no_programme_and_runs_the_stored_segments(
        self, database_url: str
    ) -> None:
        async with running_server(database_url) as server:
            token = await server.token(Role.INSTRUCTOR)
            pid = await make_participant(server, token)
            database = server.app.state.sessionmaker.kw["bind"]
            async with server.client(token=token) as tablet:
                with statements(database) as seen:
                    started = await tablet.call("session.start", participant_id=pid)
                assert seen  # the participant's reads and the session's insert
                assert not [s for s in seen if re.search(r"\b(FROM|JOIN)\s+programme_", s, re.I)]
                # a new participant: the programme's first run, week 1 run 1
                assert (started["week"], started["run"]) == (1, 1)
                await tablet.call("session.subscribe", session_id=started["session_id"])
                intro = await tablet.wait(lambda: tablet.of("session_started"))
                stored = await _segments_stored(server, week=1, run=1)
                assert intro[0]["segments"] == stored

    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_the_engine_chooses_the_run_the_database_would(self, database_url: str) -> None:
        async with running_server(database_url) as server:
            engine = AppState(server.app)[ENGINE]
            assert len(engine.programme) == 27  # nine weeks of three runs
            bare = dataclasses.replace(engine, programme={})  # reads the database
            async with server.app.state.sessionmaker() as db:
                for completed in (0, 1, 5, 26, 40):  # past the last: the last again
                    held = await _chosen(db, engine, runs_completed=completed, week=None, run=None)
                    read = await _chosen(db, bare, runs_completed=completed, week=None, run=None)
                    assert held == read
                for week, run in ((1, 1), (4, 2), (9, 3)):
                    held = await _chosen(db, engine, runs_completed=0, week=week, run=run)
                    read = await _chosen(db, bare, runs_completed=0, week=week, run=run)
                    assert held == read and (held[1].week, held[1].run) == (week, run)


class TestSubscribe:
    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_a_live_session_is_not_read_to_know_it_exists(self, database_url: str) -> None:
        async with running_server(database_url) as server:
            token = await server.token(Role.INSTRUCTOR)
            pid = await make_participant(server, token)
            database = server.app.state.sessionmaker.kw["bind"]
            async with server.client(token=token) as tablet:
                sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
                with statements(database) as seen:
                    await tablet.call("session.subscribe", session_id=sid)
                reads = [s for s in seen if s.lstrip().upper().startswith("SELECT")]
                assert len(reads) == 1 and "session_event" in reads[0]
                with pytest.raises(CommandFailed) as refused:
                    await tablet.call("session.subscribe", session_id=sid + 1000)
                assert refused.value.code == "not_found"


class TestRollback:
    async def test_a_session_that_only_read_makes_no_rollback_trip(
        self, tmp_path: Any, monkeypatch: pytest.MonkeyPatch
    ) -> None:
        rollbacks: list[bool] = []
        original = aiosqlite.Connection.rollback

        async def counted(self: aiosqlite.Connection) -> None:
            rollbacks.append(self.in_transaction)
            await original(self)

        monkeypatch.setattr(aiosqlite.Connection, "rollback", counted)
        database = create_engine(f"sqlite+aiosqlite:///{tmp_path / 'x.db'}")
        sessionmaker = create_sessionmaker(database)
        try:
            async with database.begin() as connection:
                await connection.execute(text("CREATE TABLE t (a INTEGER)"))
            async with sessionmaker() as db:
                assert await db.scalar(text("SELECT count(*) FROM t")) == 0
            assert rollbacks == []
            # a write that fails is still rolled back: its row is gone, the next write goes in
            with pytest.raises(RuntimeError):
                async with sessionmaker() as db:
                    await db.execute(text("INSERT INTO t VALUES (1)"))
                    raise RuntimeError
            assert rollbacks == [True]
            async with sessionmaker() as db, db.begin():
                await db.execute(text("INSERT INTO t VALUES (2)"))
            async with sessionmaker() as db:
                assert (await db.execute(text("SELECT a FROM t"))).scalars().all() == [2]
        finally:
            await database.dispose()
