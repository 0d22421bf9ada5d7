"""Programme database: seeding the plan and reading runs with their segments."""

from __future__ import annotations

from sqlalchemy import func, select
from sqlalchemy.ext.asyncio import AsyncSession
from sqlalchemy.orm import selectinload

from app.programme.models import ProgrammeRun, ProgrammeSegment
from app.programme.plan import PlannedRun
from app.programme.schemas import ProgrammeRunOut, SegmentOut


async def count_runs(session: AsyncSession) -> int:
    """How many programme runs the database holds."""
    return (await session.scalar(select(func.count()).select_from(ProgrammeRun))) or 0


async def seed(session: AsyncSession, *, plan: list[PlannedRun]) -> None:
    """Store the plan's runs and segments."""
    for planned in plan:
        run = ProgrammeRun(week=planned.week, run=planned.run, position=planned.position)
        run.segments = [
            ProgrammeSegment(position=i, kind=s.kind, seconds=s.seconds)
            for i, s in enumerate(planned.segments, start=1)
        ]
        session.add(run)
    await session.flush()


def _out(run: ProgrammeRun, *, include_cooldown: bool) -> ProgrammeRunOut:
    segments = [
        SegmentOut.model_validate(s)
        for s in run.segments
        if include_cooldown or s.kind != "cooldown"
    ]
    return ProgrammeRunOut(
        id=run.id,
        week=run.week,
        run=run.run,
        position=run.position,
        total_seconds=sum(s.seconds for s in segments),
        segments=segments,
    )


async def list_runs(session: AsyncSession, *, include_cooldown: bool) -> list[ProgrammeRunOut]:
    """All runs in programme order; the cool-down walk only if the setting keeps it."""
    runs = await session.scalars(
        select(ProgrammeRun)
        .options(selectinload(ProgrammeRun.segments))
        .order_by(ProgrammeRun.position)
    )
    return [_out(run, include_cooldown=include_cooldown) for run in runs]


async def get_run(
    session: AsyncSession, *, week: int, run: int, include_cooldown: bool
) -> ProgrammeRunOut | None:
    """One run by week and number, or None."""
    found = await session.scalar(
        select(ProgrammeRun)
        .options(selectinload(ProgrammeRun.segments))
        .where(ProgrammeRun.week == week, ProgrammeRun.run == run)
    )
    return None if found is None else _out(found, include_cooldown=include_cooldown)
