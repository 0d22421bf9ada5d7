"""The one way a session ends, whichever scenario runs it: what its log still holds is
committed, then in one transaction the session row is closed, `session_ended` appended (and,
with several processes, its lease let go), and only after that commit is it published."""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from typing import Any

from sqlalchemy.ext.asyncio import AsyncSession

from app.db import writing
from app.robot import virtual
from app.sessions import leases, service
from app.sessions.engine import Engine
from app.sessions.kinds import Status
from app.sessions.log import EventLog, channel, wire
from app.sessions.models import Session

# Work of the scenario's own in the closing transaction (the coach folds the run into the
# participant's record and adds it to the summary).
Closing = Callable[[AsyncSession, dict[str, Any]], Awaitable[None]]


async def close(
    engine: Engine,
    log: EventLog,
    *,
    status: Status,
    reason: str,
    summary: Callable[[], dict[str, Any]],
    feature_schema_version: int,
    closing: Closing | None = None,
    closed: Callable[[dict[str, Any]], None],
) -> None:
    """End the session atomically: `summary` is taken once the log is flushed, `closing` runs
    in the transaction, `closed` (the runner lets go of the session) after it commits and
    before anyone is told."""
    await log.flush(at=engine.clock.wall(), feature_schema_version=feature_schema_version)
    final = summary()
    session_id = log.session_id
    async with writing(engine.sessionmaker) as db:
        if log.lease is not None:  # refused (`LeaseLost`) if another process took it over
            await leases.release(db, session_id=session_id, lease=log.lease)
        session = await db.get(Session, session_id)
        assert session is not None
        if closing is not None:
            await closing(db, final)
        session.status = status.value
        session.ended_at = engine.clock.wall()
        session.end_reason = reason
        session.summary = final
        # Counted once committed: a close cut off (the watchdog's 5 s) and tried again would
        # otherwise leave its seq unused, a gap before `session_ended` (issue 31's bench).
        seq = log.seq + 1
        ended = {"status": status.value, "reason": reason, "summary": final}
        await service.append(
            db,
            session_id=session_id,
            seq=seq,
            at=engine.clock.wall(),
            type="session_ended",
            payload=ended,
        )
    log.seq = seq
    closed(final)
    engine.hub.publish(
        channel(session_id),
        wire(
            session_id=session_id,
            seq=log.seq,
            at=engine.clock.wall(),
            type="session_ended",
            payload=ended,
        ),
    )
    virtual.rest(engine.hub, session_id, status.value)
