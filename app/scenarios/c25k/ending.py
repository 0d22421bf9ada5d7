"""The end of a live C25K session: the shared close (app/sessions/close.py), with the run
folded into the user record in its transaction."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from sqlalchemy.ext.asyncio import AsyncSession

from app.participants import service as participants
from app.participants.models import Participant
from app.scenarios.c25k.state import C25K_SCHEMA
from app.sessions.close import close
from app.sessions.models import Status

if TYPE_CHECKING:
    from app.scenarios.c25k.runner import SessionRunner


async def finish(runner: SessionRunner, status: Status, reason: str) -> None:
    """Close the session, fold the run into the user record, log its summary."""

    async def fold_the_run(db: AsyncSession, summary: dict[str, Any]) -> None:
        participant = await db.get(Participant, runner.participant_id)
        assert participant is not None
        running = runner.analyser.running
        if status is Status.COMPLETED and running.count:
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
        runner.engine.live.pop(runner.id, None)

    await close(
        runner.engine,
        runner.log,
        status=status,
        reason=reason,
        summary=lambda: summary(runner),
        feature_schema_version=C25K_SCHEMA.version,
        closing=fold_the_run,
        closed=closed,
    )


def summary(runner: SessionRunner) -> dict[str, Any]:
    """What the run did: the session's summary, stored with its end."""
    learner = runner.engine.learner
    return {
        "elapsed_s": round(runner.elapsed, 1),
        "suggestions": runner.stats.suggestions,
        "outcomes": dict(sorted(runner.stats.outcomes.items())),
        "executed": runner.stats.executed,
        "robot_errors": runner.stats.robot_errors,
        "instances_added": runner.stats.instances,
        "threshold": {
            "style": learner.style.threshold,
            "action_type": learner.action_type.threshold,
        },
    }
