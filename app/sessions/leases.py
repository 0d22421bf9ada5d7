"""One owner per live session when several server processes share the database (issue 12).

The process that starts a session writes its lease; every `RENEW_S` it extends the leases of
the sessions it runs. A process that dies stops renewing: once a lease has lapsed for
`LEASE_S`, the first process whose compare-and-set on `expires_at` succeeds takes the session
over (`live.resume`): it rebuilds the learner from the stored instances, carries on the log
from its last `seq` and announces `session_resumed`.
"""

from __future__ import annotations

import asyncio
import logging
from datetime import datetime, timedelta

from sqlalchemy import delete, select, update
from sqlalchemy.ext.asyncio import AsyncSession

from app.sessions.engine import Engine
from app.sessions.models import Session, SessionLease, Status

LEASE_S = 5.0  # a lease not renewed for this long means its process is gone
RENEW_S = 1.0
log = logging.getLogger("insitu.leases")


def _until(at: datetime) -> datetime:
    return at + timedelta(seconds=LEASE_S)


async def claim(db: AsyncSession, *, session_id: int, owner: str, at: datetime) -> None:
    db.add(SessionLease(session_id=session_id, owner=owner, expires_at=_until(at)))
    await db.flush()


async def release(db: AsyncSession, *, session_id: int) -> None:
    await db.execute(delete(SessionLease).where(SessionLease.session_id == session_id))


async def let_go(db: AsyncSession, *, session_id: int, owner: str, at: datetime) -> None:
    """Hand a session's lease on: left lapsed, it is taken at another keeper's next round."""
    await db.execute(
        update(SessionLease)
        .where(SessionLease.session_id == session_id, SessionLease.owner == owner)
        # LEASE_S in the past: lapsed even on a machine whose clock is a few seconds behind.
        .values(expires_at=at - timedelta(seconds=LEASE_S))
    )


async def keep(engine: Engine, stopping: asyncio.Event) -> None:
    """Renew this process's leases and take over lapsed ones until `stopping` is set.

    It is stopped by the event, between rounds, never cancelled in the middle of one: a
    transaction cut off half way would keep its connection from going back to the pool."""
    from app.scenarios.c25k import live  # live imports this module's claim and release

    assert engine.owner is not None
    while not stopping.is_set():
        await engine.clock.sleep(RENEW_S)
        if stopping.is_set():
            return
        try:
            now = engine.clock.wall()
            async with engine.sessionmaker() as db, db.begin():
                if engine.live:
                    await db.execute(
                        update(SessionLease)
                        .where(
                            SessionLease.owner == engine.owner,
                            SessionLease.session_id.in_(list(engine.live)),
                        )
                        .values(expires_at=_until(now))
                    )
                lapsed = (
                    await db.scalars(
                        select(SessionLease.session_id)
                        .join(Session, Session.id == SessionLease.session_id)
                        .where(
                            SessionLease.expires_at < now,
                            Session.status == Status.RUNNING.value,
                        )
                    )
                ).all()
            for session_id in lapsed:
                async with engine.sessionmaker() as db, db.begin():
                    won = await db.execute(
                        update(SessionLease)
                        .where(
                            SessionLease.session_id == session_id,
                            SessionLease.expires_at < now,
                        )
                        .values(owner=engine.owner, expires_at=_until(now))
                    )
                if won.rowcount == 1 and session_id not in engine.live:  # type: ignore[attr-defined]
                    await live.resume(engine, session_id=session_id)
                    engine.takeovers += 1
                    log.warning("took over session %s", session_id)
        except asyncio.CancelledError:
            raise
        except Exception:  # the next round tries again; the server must not stop over it
            log.exception("lease keeping failed")
