"""Seeding: the programme and demo people go into an empty database once, never twice."""

from __future__ import annotations

import asyncio

from sqlalchemy import func, select

from app import migrate
from app.auth.models import StaffAccount
from app.db import create_engine, create_sessionmaker, transaction
from app.participants.models import Participant
from app.seeding import Seeded, seed_empty


async def _count(url: str, model: type) -> int:
    engine = create_engine(url)
    async with engine.connect() as connection:
        n = (await connection.execute(select(func.count()).select_from(model))).scalar_one()
    await engine.dispose()
    return int(n)


class TestSeeding:
    async def test_an_empty_database_gets_programme_and_demo_people_once(
        self, empty_database_url: str
    ):
        await asyncio.to_thread(migrate.upgrade, empty_database_url)
        engine = create_engine(empty_database_url)
        makers = create_sessionmaker(engine)
        async with transaction(makers) as session:
            first = await seed_empty(session, demo=True)
        async with transaction(makers) as session:
            await session.delete(await session.scalar(select(Participant).limit(1)))
        async with transaction(makers) as session:
            second = await seed_empty(session, demo=True)
        await engine.dispose()

        assert first == Seeded(runs=27, participants=5, staff=2)
        assert second is None
        assert await _count(empty_database_url, Participant) == 4  # the deleted one stays gone
        assert await _count(empty_database_url, StaffAccount) == 2
