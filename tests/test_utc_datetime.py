"""`UTCDateTime`: every stored time comes back timezone-aware in UTC, on SQLite and PostgreSQL;
the exports still write times as they did (without an offset from SQLite, with it from
PostgreSQL: app/research/stamps.py)."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta, timezone

from sqlalchemy import select

from app.db import create_engine, create_sessionmaker, transaction
from app.kit.roles import Role
from app.research.datapackage import DATASETS
from app.research.export import Filters, rows
from app.sessions.kinds import Status
from app.sessions.models import Session
from app.studies.models import Study
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

NOON = datetime(2026, 1, 5, 12, 0, 0, 250_000, tzinfo=UTC)


async def stored(database_url: str, name: str, at: datetime) -> datetime:
    """`at` written as a study's creation time, then read back in a new session."""
    database = create_engine(database_url)
    sessionmaker = create_sessionmaker(database)
    try:
        async with transaction(sessionmaker) as db:
            db.add(Study(name=name, created_at=at))
        async with sessionmaker() as db:
            found = await db.scalar(select(Study.created_at).where(Study.name == name))
    finally:
        await database.dispose()
    assert found is not None
    return found


class TestUTCDateTime:
    async def test_a_utc_time_comes_back_aware_and_equal(self, database_url):
        back = await stored(database_url, "utc", NOON)
        assert back == NOON
        assert back.utcoffset() == timedelta(0)

    async def test_another_offset_is_stored_as_the_same_instant_in_utc(self, database_url):
        paris = NOON.astimezone(timezone(timedelta(hours=1)))  # 13:00:00.25+01:00
        back = await stored(database_url, "paris", paris)
        assert back.isoformat() == "2026-01-05T12:00:00.250000+00:00"

    async def test_a_naive_time_is_taken_as_utc(self, database_url):
        back = await stored(database_url, "naive", NOON.replace(tzinfo=None))
        assert back.isoformat() == "2026-01-05T12:00:00.250000+00:00"


class TestExportedTimes:
    async def test_the_sessions_export_writes_times_as_it_always_has(self, database_url):
        async with running_server(database_url) as server:
            instructor = await server.token(Role.INSTRUCTOR)
            pid = await make_participant(server, instructor)
            async with transaction(server.app.state.sessionmaker) as db:
                db.add(
                    Session(
                        participant_id=pid,
                        scenario="c25k",
                        condition="supervised",
                        status=Status.COMPLETED.value,
                        started_at=NOON,
                        ended_at=NOON + timedelta(minutes=30),
                    )
                )
            chosen = DATASETS["sessions"]
            found = [r async for r in rows(server.app.state.sessionmaker, chosen, Filters())]
        (row,) = found
        offset = "" if database_url.startswith("sqlite") else "+00:00"
        assert row["started_at"] == f"2026-01-05T12:00:00.250000{offset}"
        assert row["ended_at"] == f"2026-01-05T12:30:00.250000{offset}"
