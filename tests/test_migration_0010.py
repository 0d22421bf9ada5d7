"""Issue 23, item 9: migration 0010 gives every participant a picture the kiosk can draw."""

from __future__ import annotations

import asyncio

import pytest
from alembic import command
from pydantic import ValidationError
from sqlalchemy import text

from app import migrate
from app.db import create_engine
from app.participants.icons import ICONS
from app.participants.schemas import ParticipantCreate
from app.settings import ROOT
from tests.test_participants import participant


def test_every_picture_name_has_its_vendored_file_and_no_file_is_unnamed() -> None:
    files = {p.stem for p in (ROOT / "frontend" / "vendor" / "twemoji").glob("*.svg")}
    assert files == set(ICONS)
    assert len(ICONS) == 25


async def test_upgrade_gives_unknown_icons_a_picture_and_keeps_known_ones(
    empty_database_url: str,
) -> None:
    config = migrate.alembic_config(empty_database_url)
    await asyncio.to_thread(command.upgrade, config, "0009")
    engine = create_engine(empty_database_url)
    person = participant()
    columns = [k for k in person if not isinstance(person[k], dict | list) and k != "code"]
    names = ", ".join(columns)
    values = ", ".join(f":{k}" for k in columns)
    async with engine.begin() as db:
        for code, icon in (("A1", "heron"), ("A2", "owl"), ("A3", "unicorn-2")):
            row = {k: person[k] for k in columns} | {"code": code, "icon": icon}
            await db.execute(
                text(
                    f"INSERT INTO participant (code, {names}, time_on_programme_s, "
                    f"runs_completed, created_at, updated_at) VALUES (:code, {values}, 0, 0, "
                    "CURRENT_TIMESTAMP, CURRENT_TIMESTAMP)"
                ),
                row,
            )
    await asyncio.to_thread(migrate.upgrade, empty_database_url)
    async with engine.connect() as db:
        icons = (await db.execute(text("SELECT code, icon FROM participant ORDER BY code"))).all()
    await engine.dispose()
    assert [tuple(r) for r in icons] == [("A1", "swan"), ("A2", "owl"), ("A3", "fox")]
    await asyncio.to_thread(migrate.check, empty_database_url)


def test_enrolment_takes_only_a_picture_there_is() -> None:
    assert ParticipantCreate(**participant(icon="otter")).icon == "otter"
    with pytest.raises(ValidationError):
        ParticipantCreate(**participant(icon="heron"))
