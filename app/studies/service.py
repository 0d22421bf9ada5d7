"""Studies and enrolments, and the condition a participant's next session should run in."""

from __future__ import annotations

from collections.abc import Sequence

from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.ext.asyncio import AsyncSession

from app.sessions.kinds import Scenario
from app.sessions.models import Session
from app.studies.models import Enrolment, Study


class DuplicateStudy(ValueError):
    pass


async def create(db: AsyncSession, *, name: str, description: str) -> Study:
    """A new study; names are unique."""
    study = Study(name=name, description=description)
    db.add(study)
    try:
        async with db.begin_nested():
            await db.flush()
    except IntegrityError as error:
        raise DuplicateStudy(name) from error
    return study


async def list_studies(db: AsyncSession) -> Sequence[Study]:
    return (await db.scalars(select(Study).order_by(Study.id))).all()


async def enrol(
    db: AsyncSession, *, study_id: int, participant_id: int, schedule: list[str], label: str | None
) -> Enrolment:
    """Enrol (or re-schedule) a participant: their conditions for sessions 1, 2, ..."""
    found = select(Enrolment).where(
        Enrolment.study_id == study_id, Enrolment.participant_id == participant_id
    )
    enrolment = await db.scalar(found)
    if enrolment is None:
        enrolment = Enrolment(
            study_id=study_id, participant_id=participant_id, schedule=schedule, label=label
        )
        try:
            async with db.begin_nested():
                db.add(enrolment)
                await db.flush()
            return enrolment
        except IntegrityError:  # enrolled by a request at the same time (was a 500): re-schedule
            enrolment = await db.scalar(found)
            assert enrolment is not None
    enrolment.schedule, enrolment.label = schedule, label
    await db.flush()
    return enrolment


async def enrolments(db: AsyncSession, *, study_id: int) -> Sequence[Enrolment]:
    return (
        await db.scalars(
            select(Enrolment).where(Enrolment.study_id == study_id).order_by(Enrolment.id)
        )
    ).all()


async def current(db: AsyncSession, *, participant_id: int) -> Enrolment | None:
    """The participant's latest enrolment, if any."""
    return await db.scalar(
        select(Enrolment)
        .where(Enrolment.participant_id == participant_id)
        .order_by(Enrolment.id.desc())
        .limit(1)
    )


async def sessions_done(db: AsyncSession, *, study_id: int, participant_id: int) -> int:
    count = await db.scalar(
        select(func.count()).where(
            Session.study_id == study_id,
            Session.participant_id == participant_id,
            Session.scenario == Scenario.C25K.value,
            Session.status == "completed",
        )
    )
    return int(count or 0)
