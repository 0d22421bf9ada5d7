"""Preparing the database at start-up, once, however many processes start together (issue 18).

Two replicas started on an empty PostgreSQL both ran the migrations and both seeded the
programme; one crashed on `uq_programme_run_position` (and three raced Alembic on `pg_type`).
Every process now takes one PostgreSQL advisory lock (a file lock beside an SQLite database)
around the migrations and the seeding: the first does the work, the others wait and find it
done (both steps are idempotent).
"""

from __future__ import annotations

import asyncio
import contextlib
import fcntl
from collections.abc import AsyncIterator
from pathlib import Path

from sqlalchemy import text
from sqlalchemy.engine import make_url

from app import migrate
from app.db import create_engine, create_sessionmaker, transaction
from app.seeding import Seeded, seed_empty
from app.settings import Settings

# Any number the processes of this application agree on: "insitu" read as base-36 digits.
LOCK_KEY = 1_717_964_906


@contextlib.asynccontextmanager
async def startup_lock(url: str) -> AsyncIterator[None]:
    """Held by one process at a time, for as long as the block runs."""
    parsed = make_url(url)
    if parsed.get_backend_name() == "sqlite":
        if not parsed.database or parsed.database == ":memory:":
            yield
            return
        lock = Path(f"{parsed.database}.startup-lock")
        lock.parent.mkdir(parents=True, exist_ok=True)
        handle = await asyncio.to_thread(lock.open, "w")
        with handle:
            await asyncio.to_thread(fcntl.flock, handle, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(handle, fcntl.LOCK_UN)
        return
    engine = create_engine(url)
    try:
        async with engine.connect() as connection:
            await connection.execute(text("SELECT pg_advisory_lock(:key)"), {"key": LOCK_KEY})
            await connection.commit()
            try:
                yield
            finally:
                await connection.execute(text("SELECT pg_advisory_unlock(:key)"), {"key": LOCK_KEY})
                await connection.commit()
    finally:
        await engine.dispose()


async def prepare(settings: Settings) -> Seeded | None:
    """Migrate to head and seed an empty database, under the start-up lock."""
    async with startup_lock(settings.database_url):
        # Alembic runs its own event loop (migrations/env.py): in a thread without one.
        await asyncio.to_thread(migrate.upgrade, settings.database_url)
        engine = create_engine(settings.database_url)
        try:
            async with transaction(create_sessionmaker(engine)) as session:
                demo = settings.seed_demo_data and settings.environment == "development"
                return await seed_empty(session, demo=demo)
        finally:
            await engine.dispose()
