"""The end of a live C25K session: the shared close (app/sessions/close.py), with the run
folded into the user record in its transaction."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from sqlalchemy.ext.asyncio import AsyncSession

from app.participants import service as participants
from app.participants.models import Participant
from app.scenarios.c25k.state import C25K_SCHEMA
from app.sessions.close import close
from app.sessions.kinds import Status

if TYPE_CHECKING:
    from app.scenarios.c25k.runner import SessionRunner


async def finish(runner: SessionRunner, status: Status, reason: str) -> None:
    """Close the session, fold the run into the user record, log its summary."""
    coach, engine = runner.coach, runner.engine

    async def fold_the_run(db: AsyncSession, summary: dict[str, Any]) -> None:
        running = coach.analyser.running
        if status is Status.COMPLETED and running.count:  # else the record is not read at all
            participant = await db.get(Participant, runner.participant_id)
            assert participant is not None
            await participants.record_run(
                db,
                participant=participant,
                seconds=runner.elapsed,
                mean_speed_kmh=running.mean,
                top_speed_kmh=running.top,
            )
            summary["user_record"] = {
                "time_on_programme_s": participant.time_on_programme_s,
                "average_speed_kmh": participant.average_speed_kmh,
                "best_speed_kmh": participant.best_speed_kmh,
                "runs_completed": participant.runs_completed,
            }

    def closed(summary: dict[str, Any]) -> None:
        runner.final_summary = summary
        runner.done.set()
        engine.live.pop(runner.id, None)

    await close(
        engine,
        runner.log,
        status=status,
        reason=reason,
        summary=lambda: coach.summary(engine.clock.now()),
        feature_schema_version=C25K_SCHEMA.version,
        closing=fold_the_run,
        closed=closed,
    )
