"""Sessions and their event log: create, append (per-session seq), read back."""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime
from typing import Any

from sqlalchemy import Text, cast, func, select
from sqlalchemy.ext.asyncio import AsyncSession

from app.participants.models import Participant
from app.programme.models import ProgrammeRun
from app.sessions.kinds import Condition, Status
from app.sessions.models import Session, SessionEvent

LAST_POSITION = 27


async def create(
    db: AsyncSession, *, participant_id: int, programme_run_id: int, condition: Condition
) -> Session:
    """A new pending session."""
    session = Session(
        participant_id=participant_id,
        programme_run_id=programme_run_id,
        condition=condition.value,
        status=Status.PENDING.value,
    )
    db.add(session)
    await db.flush()
    return session


async def next_run(db: AsyncSession, *, runs_completed: int) -> ProgrammeRun:
    """The programme run after the ones completed (the last one again once all are done)."""
    position = min(runs_completed + 1, LAST_POSITION)
    run = await db.scalar(select(ProgrammeRun).where(ProgrammeRun.position == position))
    if run is None:
        raise LookupError(f"the programme has no run at position {position}; is it seeded?")
    return run


async def append(
    db: AsyncSession,
    *,
    session_id: int,
    seq: int,
    at: datetime,
    type: str,
    payload: dict[str, Any],
) -> SessionEvent:
    """Add one event to the log (the caller owns the seq counter and commits)."""
    event = SessionEvent(session_id=session_id, seq=seq, at=at, type=type, payload=payload)
    db.add(event)
    return event


async def events_after(
    db: AsyncSession, *, session_id: int, after_seq: int, types: Sequence[str] | None = None
) -> Sequence[SessionEvent]:
    """The session's events with seq above `after_seq`, in order."""
    query = select(SessionEvent).where(
        SessionEvent.session_id == session_id, SessionEvent.seq > after_seq
    )
    if types is not None:
        query = query.where(SessionEvent.type.in_(types))
    return (await db.scalars(query.order_by(SessionEvent.seq))).all()


async def event_page(
    db: AsyncSession, *, session_id: int, after_seq: int, limit: int
) -> Sequence[tuple[int, datetime, str, str]]:
    """Up to `limit` of the session's events after `after_seq`, in order, as plain rows
    (seq, at, type, payload as JSON text): a replay's page, without building ORM objects. The
    payload is left as text for the worker that encodes the page to decode: read as JSON, its
    500 decodes ran on the loop, where SQLAlchemy's async results are processed."""
    query = (
        select(
            SessionEvent.seq, SessionEvent.at, SessionEvent.type, cast(SessionEvent.payload, Text)
        )
        .where(SessionEvent.session_id == session_id, SessionEvent.seq > after_seq)
        .order_by(SessionEvent.seq)
        .limit(limit)
    )
    return (await db.execute(query)).all()


async def last_utterances(db: AsyncSession, *, participant_id: int) -> dict[tuple[str, str], int]:
    """Per {dialogue, style}: the index of the utterance this participant heard last. The
    dialogue is the action's own but for the warm-up's and cool-down's cues (`dialogue` in the
    payload; older logs lack it and count those under their walk)."""
    rows = await db.execute(
        select(SessionEvent.payload)
        .join(Session, Session.id == SessionEvent.session_id)
        .where(Session.participant_id == participant_id, SessionEvent.type == "action_executed")
        .order_by(SessionEvent.session_id, SessionEvent.seq)
    )
    last: dict[tuple[str, str], int] = {}
    for (payload,) in rows:
        if payload.get("utterance_index") is not None:
            dialogue = payload.get("dialogue") or payload["action"]
            last[(dialogue, payload["style"])] = int(payload["utterance_index"])
    return last


INTERRUPTED = "interrupted: the server stopped while the session ran"


async def close_interrupted(db: AsyncSession, *, at: datetime) -> list[int]:
    """Sessions a crash left running (no live loop can own them after a restart): each gets a
    `session_ended` event after its last one and is closed as aborted, with the reason."""
    stranded = (
        await db.scalars(
            select(Session).where(Session.status.in_((Status.RUNNING.value, Status.PENDING.value)))
        )
    ).all()
    for session in stranded:
        last = await db.scalar(
            select(func.max(SessionEvent.seq)).where(SessionEvent.session_id == session.id)
        )
        db.add(
            SessionEvent(
                session_id=session.id,
                seq=(last or 0) + 1,
                at=at,
                type="session_ended",
                payload={"status": Status.ABORTED.value, "reason": INTERRUPTED, "summary": None},
            )
        )
        session.status, session.end_reason, session.ended_at = Status.ABORTED.value, INTERRUPTED, at
    await db.flush()
    return [s.id for s in stranded]


async def running_elsewhere(
    db: AsyncSession, *, here: Sequence[int], at: datetime
) -> list[dict[str, Any]]:
    """The coach's running sessions that other processes own, as `sessions.list` lists them.

    Behind a proxy a tablet's socket lands on any process, not on the one running its session
    (found by the nginx test: the tablet said "No live sessions"). The mode is the condition's:
    a switch to autonomous on the owner shows once the tablet subscribes and gets a state.
    """
    last = (
        select(SessionEvent.session_id, func.max(SessionEvent.seq).label("seq"))
        .group_by(SessionEvent.session_id)
        .subquery()
    )
    rows = await db.execute(
        select(Session, Participant.display_name, ProgrammeRun.week, ProgrammeRun.run, last.c.seq)
        .join(Participant, Participant.id == Session.participant_id)
        .join(ProgrammeRun, ProgrammeRun.id == Session.programme_run_id)
        .outerjoin(last, last.c.session_id == Session.id)
        .where(Session.status == Status.RUNNING.value, Session.id.not_in(list(here)))
        .order_by(Session.id)
    )
    listed = []
    for session, name, week, run, seq in rows:
        started = session.started_at or at
        condition = Condition(session.condition)
        mode = {Condition.SUPERVISED: "supervised", Condition.HEURISTIC: "heuristic"}.get(
            condition, "autonomous"
        )
        listed.append(
            {
                "session_id": session.id,
                "participant_id": session.participant_id,
                "display_name": name,
                "week": week,
                "run": run,
                "condition": condition.value,
                "mode": mode,
                "elapsed_s": round(max((at - started).total_seconds(), 0.0), 1),
                "last_seq": seq or 0,
            }
        )
    return listed
