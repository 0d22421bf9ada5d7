"""Load `seeds/` into an empty database: the programme, and demo people in development."""

from __future__ import annotations

import json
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
    for person in people:
        await participants.create(session, data=ParticipantCreate.model_validate(person))
    accounts = _json(SEEDS / "demo_staff.json")
    for account in accounts:
        await staff.create_staff(
            session,
            email=str(account["email"]),
            password=str(account["password"]),
            role=Role(str(account["role"])),
        )
    return Seeded(runs=len(plan), participants=len(people), staff=len(accounts))
