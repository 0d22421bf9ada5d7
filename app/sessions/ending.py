"""The end of a live C25K session: the log flushed, the run folded into the user record, the
session row closed and `session_ended` appended in one transaction, and only then published."""

from __future__ import annotations

from typing import TYPE_CHECKING

from app.participants import service as participants
from app.participants.models import Participant
from app.scenarios.c25k.state import C25K_SCHEMA
from app.sessions import leases, service
from app.sessions.log import channel, wire
from app.sessions.models import Session, Status

if TYPE_CHECKING:
    from app.scenarios.c25k.runner import SessionRunner


async def finish(runner: SessionRunner, status: Status, reason: str) -> None:
    """Close the session, fold the run into the user record, log its summary."""
    await runner.log.flush(
        at=runner.engine.clock.wall(), feature_schema_version=C25K_SCHEMA.version
    )
    summary = runner.summary()
    async with runner.engine.sessionmaker() as db, db.begin():
        if runner.engine.owner is not None:
            await leases.release(db, session_id=runner.id)
        session = await db.get(Session, runner.id)
        participant = await db.get(Participant, runner.participant_id)
        assert session is not None and participant is not None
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
        session.status = status.value
        session.ended_at = runner.engine.clock.wall()
        session.end_reason = reason
        session.summary = summary
        runner.log.seq += 1
        ended = {"status": status.value, "reason": reason, "summary": summary}
        await service.append(
            db,
            session_id=runner.id,
            seq=runner.log.seq,
            at=runner.engine.clock.wall(),
            type="session_ended",
            payload=ended,
        )
    runner.final_summary = summary
    runner.done.set()
    runner.engine.live.pop(runner.id, None)
    runner.engine.hub.publish(
        channel(runner.id),
        wire(
            session_id=runner.id,
            seq=runner.log.seq,
            at=runner.engine.clock.wall(),
            type="session_ended",
            payload=ended,
        ),
    )
