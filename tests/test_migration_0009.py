"""Issue 17: migration 0009 gives existing accounts token keys and closes the duplicate live
sessions the start race left, so that the one-live-session index can be built."""

from __future__ import annotations

import asyncio

from alembic import command
from sqlalchemy import inspect, text

from app import migrate
from app.db import create_engine
from tests.test_participants import participant


async def test_upgrade_keys_every_account_and_keeps_the_newest_live_session(
    empty_database_url: str,
):
    config = migrate.alembic_config(empty_database_url)
    await asyncio.to_thread(command.upgrade, config, "0008")
    engine = create_engine(empty_database_url)
    person = participant()
    columns = ", ".join(k for k in person if not isinstance(person[k], dict | list))
    values = ", ".join(f":{k}" for k in columns.split(", "))
    async with engine.begin() as db:
        for email in ("a@t.lab", "b@t.lab"):
            await db.execute(
                text(
                    "INSERT INTO staff_account (email, password_hash, role, created_at) "
                    "VALUES (:e, 'x', 'admin', CURRENT_TIMESTAMP)"
                ),
                {"e": email},
            )
        await db.execute(
            text(
                f"INSERT INTO participant ({columns}, time_on_programme_s, runs_completed, "
                f"created_at, updated_at) VALUES ({values}, 0, 0, CURRENT_TIMESTAMP, "
                "CURRENT_TIMESTAMP)"
            ),
            {k: person[k] for k in columns.split(", ")},
        )
        for status in ("running", "running", "completed", "pending"):
            await db.execute(
                text(
                    "INSERT INTO session (participant_id, scenario, condition, status, created_at)"
                    " VALUES (1, 'c25k', 'supervised', :s, CURRENT_TIMESTAMP)"
                ),
                {"s": status},
            )
    await asyncio.to_thread(migrate.upgrade, empty_database_url)
    async with engine.connect() as db:
        keys = (await db.execute(text("SELECT token_key FROM staff_account"))).scalars().all()
        statuses = (await db.execute(text("SELECT id, status FROM session ORDER BY id"))).all()
        indexes = await db.run_sync(lambda c: inspect(c).get_indexes("session"))
    await engine.dispose()
    assert len(keys) == 2 and len(set(keys)) == 2 and all(len(k) == 32 for k in keys)
    assert [s for _, s in statuses] == ["aborted", "aborted", "completed", "pending"]
    assert any(i["name"] == "uq_session_one_live_per_participant" for i in indexes)
    await asyncio.to_thread(migrate.check, empty_database_url)
