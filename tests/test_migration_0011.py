"""Issue 33, item 12: migration 0011 lets a record's scores and resting rate be "not known"."""

from __future__ import annotations

import asyncio

from alembic import command
from sqlalchemy import text

from app import migrate
from app.db import create_engine
from tests.test_participants import participant

INSERT = (
    "INSERT INTO participant (code, display_name, icon, extroversion, agreeableness,"
    " conscientiousness, emotional_stability, openness, activity_level, elaboration_self,"
    " elaboration_expert, resting_heart_rate, time_on_programme_s, runs_completed, created_at,"
    " updated_at) VALUES (:code, :display_name, :icon, :extroversion, :agreeableness,"
    " :conscientiousness, :emotional_stability, :openness, :activity_level, :elaboration_self,"
    " :elaboration_expert, :resting_heart_rate, 0, 0, CURRENT_TIMESTAMP, CURRENT_TIMESTAMP)"
)


async def test_null_is_taken_after_and_stood_in_for_on_the_way_back(
    empty_database_url: str,
) -> None:
    await asyncio.to_thread(migrate.upgrade, empty_database_url)
    engine = create_engine(empty_database_url)
    async with engine.begin() as db:
        await db.execute(text(INSERT), participant(resting_heart_rate=None, openness=None))
    config = migrate.alembic_config(empty_database_url)
    await asyncio.to_thread(command.downgrade, config, "0010")
    async with engine.connect() as db:
        row = (
            await db.execute(
                text("SELECT openness, resting_heart_rate, extroversion FROM participant")
            )
        ).one()
    await engine.dispose()
    assert tuple(row) == (0.5, 70, 0.6)  # the scale's middle, a typical resting rate, kept
