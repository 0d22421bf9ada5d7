"""One owner per live session when several server processes share the database (issue 12).

The process that starts a session writes its lease; every `RENEW_S` it extends the leases of
the sessions it runs. A process that dies stops renewing: once a lease has lapsed for
`LEASE_S`, the first process whose compare-and-set on `expires_at` succeeds takes the session
over (the loop is `app/scenarios/c25k/keeper.py`, next to the `live.resume` it calls): it
rebuilds the learner from the stored instances, carries on the log from its last `seq` and
announces `session_resumed`.

A process that only stalled (its writer or its loop held up past `LEASE_S` on a loaded
machine) is not dead: it wakes with the session's batches still queued. So a lease is also a
fencing token: each take gives it the next `epoch`, and every write of the session (its event
log's batches, its end, its handover) checks its owner and epoch in the write's own
transaction, the lease row locked against a take until that transaction ends (`fence`).
A write of an owner that lost the lease is refused (`LeaseLost`) and its process lets go of
the session; the new owner's resume reads the log's newest `seq` after its take committed, so
every write of the old owner it could miss is one that was refused. On 66fa056 the old owner
wrote on: 71 `UniqueViolation`s on (session_id, seq) in a two-process bench under load, and
two loops answering one session's commands.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy import ColumnElement, Executable, delete, select, tuple_, update
from sqlalchemy.ext.asyncio import AsyncSession

from app.kit.errors import DomainError
from app.sessions.kinds import Status
from app.sessions.models import Session, SessionLease

LEASE_S = 5.0  # a lease not renewed for this long means its process is gone
RENEW_S = 1.0
log = logging.getLogger("insitu.leases")


@dataclass(frozen=True)
class Lease:
    """What this process holds of one session's lease: its writes carry it."""

    owner: str
    epoch: int


class LeaseLost(DomainError):
    """Another process took the session over: it is not live here (so `not_found`, which the
    command registry relays to whichever process runs the session now)."""

    def __init__(self, session_id: int) -> None:
        super().__init__("not_found", f"session {session_id} is now run by another process")
        self.session_id = session_id


def _until(at: datetime) -> datetime:
    return at + timedelta(seconds=LEASE_S)


async def claim(db: AsyncSession, *, session_id: int, owner: str, at: datetime) -> Lease:
    db.add(SessionLease(session_id=session_id, owner=owner, expires_at=_until(at), epoch=1))
    await db.flush()
    return Lease(owner, 1)


def _mine(held: dict[int, Lease]) -> ColumnElement[bool]:
    return tuple_(SessionLease.session_id, SessionLease.owner, SessionLease.epoch).in_(
        [(sid, lease.owner, lease.epoch) for sid, lease in sorted(held.items())]
    )


def fence(held: dict[int, Lease], *, dialect: str) -> Executable:
    """Read in the transaction of a write, before it: the ids of `held`'s sessions whose lease
    is still theirs (owner and epoch), each kept so until the transaction ends. PostgreSQL locks
    their rows (a take waits for the write to commit); pysqlite begins a transaction at its
    first write, not at a read, so on SQLite the check is a write that changes nothing, and
    SQLite's one write lock keeps every take out until the commit."""
    if dialect == "sqlite":
        return (
            update(SessionLease)
            .where(_mine(held))
            .values(epoch=SessionLease.epoch)
            .returning(SessionLease.session_id)
        )
    return (
        select(SessionLease.session_id)
        .where(_mine(held))
        .order_by(SessionLease.session_id)  # locked in one order by every writer
        .with_for_update(read=True)
    )


async def check(db: AsyncSession, *, session_id: int, lease: Lease) -> None:
    """Raise `LeaseLost` unless `lease` still holds the session, and keep it until commit."""
    dialect = db.get_bind().dialect.name
    if (await db.scalar(fence({session_id: lease}, dialect=dialect))) is None:
        raise LeaseLost(session_id)


async def release(db: AsyncSession, *, session_id: int, lease: Lease) -> None:
    """The session ends here: its lease goes, if it is still `lease`'s (else `LeaseLost`)."""
    await check(db, session_id=session_id, lease=lease)
    await db.execute(delete(SessionLease).where(SessionLease.session_id == session_id))


async def let_go(db: AsyncSession, *, session_id: int, lease: Lease, at: datetime) -> None:
    """Hand a session's lease on: left lapsed, it is taken at another keeper's next round."""
    await check(db, session_id=session_id, lease=lease)
    await db.execute(
        update(SessionLease)
        .where(SessionLease.session_id == session_id)
        # LEASE_S in the past: lapsed even on a machine whose clock is a few seconds behind.
        .values(expires_at=at - timedelta(seconds=LEASE_S))
    )


async def renew(db: AsyncSession, *, held: dict[int, Lease], at: datetime) -> set[int]:
    """Extend by another `LEASE_S` the leases still `held`'s; which those are. A session of
    `held` not among them was taken over (or ended) while this process was not looking."""
    if not held:
        return set()
    # Locked first in the order every writer's fence locks them: an UPDATE locks in the order it
    # finds rows, and a stalled process's group commit may hold some of these (FOR SHARE).
    await db.execute(
        select(SessionLease.session_id)
        .where(_mine(held))
        .order_by(SessionLease.session_id)
        .with_for_update()
    )
    renewed = await db.scalars(
        update(SessionLease)
        .where(_mine(held))
        .values(expires_at=_until(at))
        .returning(SessionLease.session_id)
    )
    return set(renewed.all())


async def lapsed(db: AsyncSession, *, at: datetime) -> list[int]:
    """The running sessions whose lease has not been renewed in time."""
    found = await db.scalars(
        select(SessionLease.session_id)
        .join(Session, Session.id == SessionLease.session_id)
        .where(SessionLease.expires_at < at, Session.status == Status.RUNNING.value)
    )
    return list(found.all())


async def take(db: AsyncSession, *, session_id: int, owner: str, at: datetime) -> Lease | None:
    """Compare-and-set on `expires_at`: the lease `owner` won at its next epoch, or None."""
    won = await db.scalar(
        update(SessionLease)
        .where(SessionLease.session_id == session_id, SessionLease.expires_at < at)
        .values(owner=owner, expires_at=_until(at), epoch=SessionLease.epoch + 1)
        .returning(SessionLease.epoch)
    )
    return None if won is None else Lease(owner, won)
