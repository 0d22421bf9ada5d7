"""Load `seeds/` into an empty database: the programme, and demo people in development."""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

from sqlalchemy.ext.asyncio import AsyncSession

from app.auth import service as staff
from app.kit.roles import Role
from app.participants import service as participants
from app.participants.schemas import ParticipantCreate
from app.programme import service as programme
from app.programme.plan import load_plan
from app.settings import ROOT

SEEDS = ROOT / "seeds"
log = logging.getLogger("insitu.seeding")


@dataclass(frozen=True, slots=True)
class Seeded:
    runs: int
    participants: int
    staff: int


def _json(path: Path) -> list[dict[str, object]]:
    data: list[dict[str, object]] = json.loads(path.read_text())
    return data


async def seed_empty(session: AsyncSession, *, demo: bool) -> Seeded | None:
    """Seed a database that has no programme yet; None if it was seeded before.

    The programme is the marker: once it is there nothing is loaded again, so deleting a demo
    participant does not bring them back at the next start.
    """
    if await programme.count_runs(session) > 0:
        return None
    plan = load_plan()
    await programme.seed(session, plan=plan)
    if not demo:
        return Seeded(runs=len(plan), participants=0, staff=0)
    people = _json(SEEDS / "demo_participants.json")
    made_people = 0
    for person in people:
        try:
            await participants.create(session, data=ParticipantCreate.model_validate(person))
            made_people += 1
        except participants.DuplicateCode:
            pass  # made before the first start (`insitu` CLI, the API): theirs is kept
    accounts = _json(SEEDS / "demo_staff.json")
    made_staff = 0
    for account in accounts:
        if await staff.get_by_email(session, email=str(account["email"])) is not None:
            continue  # made before the first start: kept as it is, its password untouched
        await staff.create_staff(
            session,
            email=str(account["email"]),
            password=str(account["password"]),
            role=Role(str(account["role"])),
        )
        made_staff += 1
    skipped = len(people) - made_people, len(accounts) - made_staff
    if any(skipped):  # counts only: the emails and codes are someone's
        log.warning(
            "seeding kept %d participants and %d staff accounts that existed already",
            *skipped,
        )
    return Seeded(runs=len(plan), participants=made_people, staff=made_staff)
