"""Seeding: the programme and demo people go into an empty database once, never twice."""

from __future__ import annotations

import asyncio
import logging

import pytest
from sqlalchemy import func, select

from app import migrate
from app.auth import service as staff
from app.auth.models import Role, StaffAccount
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

    async def test_a_demo_account_made_before_the_first_start_is_kept(
        self, empty_database_url: str, caplog: pytest.LogCaptureFixture
    ):
        """Issue 31: an account made with a demo email before the first `insitu serve` made
        seeding raise StaffError, and the server exit 1."""
        await asyncio.to_thread(migrate.upgrade, empty_database_url)
        engine = create_engine(empty_database_url)
        makers = create_sessionmaker(engine)
        async with transaction(makers) as session:  # as `insitu staff add` would
            await staff.create_staff(
                session, email="Instructor@insitu.local", password="mine-not-demo", role=Role.ADMIN
            )
        caplog.set_level(logging.WARNING, logger="insitu.seeding")
        async with transaction(makers) as session:
            seeded = await seed_empty(session, demo=True)
        async with transaction(makers) as session:
            kept = await staff.authenticate(
                session, email="instructor@insitu.local", password="mine-not-demo"
            )
            demo = await staff.authenticate(
                session, email="instructor@insitu.local", password="instructor-demo"
            )
        await engine.dispose()

        assert seeded == Seeded(runs=27, participants=5, staff=1)  # the researcher's is new
        assert kept is not None and kept.role == Role.ADMIN and demo is None
        assert await _count(empty_database_url, StaffAccount) == 2
        assert "kept 0 participants and 1 staff accounts" in caplog.text
        assert "insitu.local" not in caplog.text  # no one's email in the log
