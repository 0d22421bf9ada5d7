"""Migrations run on an empty SQLite file and an empty PostgreSQL database, and match the models."""

from __future__ import annotations

import asyncio

from alembic import command
from sqlalchemy import inspect

from app import migrate
from app.db import create_engine
from app.models import Base


class TestMigrations:
    async def test_upgrade_head_creates_every_table_of_the_models(self, empty_database_url: str):
        await asyncio.to_thread(migrate.upgrade, empty_database_url)
        engine = create_engine(empty_database_url)
        async with engine.connect() as connection:
            tables = await connection.run_sync(lambda c: set(inspect(c).get_table_names()))
        await engine.dispose()
        assert set(Base.metadata.tables) <= tables
        assert "alembic_version" in tables

    async def test_alembic_check_finds_no_drift_between_models_and_migrations(
        self, database_url: str
    ):
        # Raises alembic.util.CommandError if autogenerate would write anything.
        await asyncio.to_thread(migrate.check, database_url)

    async def test_downgrade_to_base_then_upgrade_again(self, database_url: str):
        config = migrate.alembic_config(database_url)
        await asyncio.to_thread(command.downgrade, config, "base")
        engine = create_engine(database_url)
        async with engine.connect() as connection:
            left = await connection.run_sync(lambda c: set(inspect(c).get_table_names()))
        await engine.dispose()
        assert left <= {"alembic_version"}
        await asyncio.to_thread(migrate.upgrade, database_url)
        await asyncio.to_thread(migrate.check, database_url)
