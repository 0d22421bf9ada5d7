"""Issue 18: replicas started together on an empty database all come up, and it is seeded once."""

from __future__ import annotations

import asyncio

import httpx
import pytest
from sqlalchemy import func, select

from app.bench import process
from app.db import create_engine, create_sessionmaker
from app.programme.models import ProgrammeRun
from tests.conftest import TEST_SECRET


@pytest.mark.parametrize("backend", ["postgres"], indirect=True)
async def test_three_processes_started_at_once_on_an_empty_database_all_serve(
    empty_database_url: str,
) -> None:
    env = {
        "APP_DATABASE_URL": empty_database_url,
        "APP_ENVIRONMENT": "development",
        "APP_AUTH__SECRET_KEY": TEST_SECRET,
    }
    # Before the start-up lock, one of two crashed on uq_programme_run_position and three
    # raced Alembic on pg_type.
    started = await asyncio.gather(
        *(asyncio.to_thread(process.serve, env) for _ in range(3)), return_exceptions=True
    )
    servers = [s for s in started if not isinstance(s, BaseException)]
    try:
        assert len(servers) == 3, [s for s in started if isinstance(s, BaseException)]
        async with httpx.AsyncClient() as http:
            for _, url in servers:
                assert (await http.get(f"{url}/api/programme")).status_code == 200
    finally:
        for server, _ in servers:
            process.stop(server)
    engine = create_engine(empty_database_url)
    async with create_sessionmaker(engine)() as db:
        runs = await db.scalar(select(func.count()).select_from(ProgrammeRun))
    await engine.dispose()
    assert runs == 27  # the programme once, not three times
