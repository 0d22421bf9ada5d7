"""One owner per live session when several server processes share the database (issue 12).

The process that starts a session writes its lease; every `RENEW_S` it extends the leases of
the sessions it runs. A process that dies stops renewing: once a lease has lapsed for
`LEASE_S`, the first process whose compare-and-set on `expires_at` succeeds takes the session
over (the loop is `app/scenarios/c25k/keeper.py`, next to the `live.resume` it calls): it
rebuilds the learner from the stored instances, carries on the log from its last `seq` and
announces `session_resumed`.
"""

from __future__ import annotations

import logging
from datetime import datetime, timedelta

from sqlalchemy import delete, select, update
from sqlalchemy.ext.asyncio import AsyncSession

from app.sessions.kinds import Status
from app.sessions.models import Session, SessionLease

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


async def renew(db: AsyncSession, *, owner: str, session_ids: list[int], at: datetime) -> None:
    """Extend the leases `owner` holds on these sessions by another `LEASE_S`."""
    if session_ids:
        await db.execute(
            update(SessionLease)
            .where(SessionLease.owner == owner, SessionLease.session_id.in_(session_ids))
            .values(expires_at=_until(at))
        )


async def lapsed(db: AsyncSession, *, at: datetime) -> list[int]:
    """The running sessions whose lease has not been renewed in time."""
    found = await db.scalars(
        select(SessionLease.session_id)
        .join(Session, Session.id == SessionLease.session_id)
        .where(SessionLease.expires_at < at, Session.status == Status.RUNNING.value)
    )
    return list(found.all())


async def take(db: AsyncSession, *, session_id: int, owner: str, at: datetime) -> bool:
    """Compare-and-set on `expires_at`: whether `owner` won the lapsed lease."""
    won = await db.execute(
        update(SessionLease)
        .where(SessionLease.session_id == session_id, SessionLease.expires_at < at)
        .values(owner=owner, expires_at=_until(at))
    )
    return bool(won.rowcount == 1)  # type: ignore[attr-defined]
