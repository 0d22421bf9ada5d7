"""The survey, and each participant's learned preferences replayed from the log."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from sqlalchemy import delete, select
from sqlalchemy.ext.asyncio import AsyncSession

from app.learning.preferences import PreferenceQ
from app.participants.models import Participant
from app.scenarios.companion.catalogue import ACTIVITIES
from app.scenarios.companion.models import SurveyRating
from app.sessions.kinds import Scenario
from app.sessions.models import Session, SessionEvent


async def set_survey(db: AsyncSession, *, participant_id: int, ratings: Mapping[str, int]) -> None:
    """Replace the participant's survey ratings with these."""
    await db.execute(delete(SurveyRating).where(SurveyRating.participant_id == participant_id))
    db.add_all(
        SurveyRating(participant_id=participant_id, activity=a, rating=r)
        for a, r in ratings.items()
    )
    await db.flush()


async def survey(db: AsyncSession, *, participant_id: int) -> dict[str, int]:
    rows = await db.execute(
        select(SurveyRating.activity, SurveyRating.rating).where(
            SurveyRating.participant_id == participant_id
        )
    )
    return {activity: rating for activity, rating in rows}


async def learned(db: AsyncSession, *, alpha: float = 0.5) -> list[dict[str, Any]]:
    """Per participant with companion sessions: code, condition (of their latest session), the
    survey, the Q-values and update counts replayed from the log, and their time with the robot."""
    sessions = (
        await db.execute(
            select(Session.id, Session.participant_id, Session.condition, Session.summary)
            .where(Session.scenario == Scenario.COMPANION.value)
            .order_by(Session.id)
        )
    ).all()
    people: dict[int, dict[str, Any]] = {}
    for _, pid, condition, summary in sessions:
        person = people.setdefault(pid, {"condition": condition, "seconds": 0.0})
        person["condition"] = condition
        person["seconds"] += float((summary or {}).get("seconds", 0.0))
    learners = {pid: PreferenceQ([a.name for a in ACTIVITIES], alpha=alpha) for pid in people}
    updates = await db.execute(
        select(Session.participant_id, SessionEvent.payload)
        .join(Session, Session.id == SessionEvent.session_id)
        .where(Session.scenario == Scenario.COMPANION.value, SessionEvent.type == "q_updated")
        .order_by(SessionEvent.session_id, SessionEvent.seq)
    )
    for pid, payload in updates:
        if payload.get("reward") is not None:
            learners[pid].update(payload["activity"], float(payload["reward"]))
    found = await db.execute(
        select(Participant.id, Participant.code).where(Participant.id.in_(people))
    )
    codes = {pid: code for pid, code in found}
    result: list[dict[str, Any]] = []
    for pid, person in people.items():
        result.append(
            {
                "participant_code": codes[pid],
                **person,
                "survey": await survey(db, participant_id=pid),
                "q": learners[pid].q,
                "updates": dict(learners[pid].updates),
            }
        )
    return result


def rows(people: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per participant and activity: the export's shape."""
    return [
        {
            "participant_code": p["participant_code"],
            "condition": p["condition"],
            "activity": a.name,
            "category": a.category,
            "survey_rating": p["survey"].get(a.name),
            "q_value": round(p["q"][a.name], 6),
            "updates": p["updates"][a.name],
        }
        for p in people
        for a in ACTIVITIES
    ]
