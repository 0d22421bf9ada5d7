"""A session (participant, programme run, condition) and its append-only event log."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import (
    JSON,
    CheckConstraint,
    ForeignKey,
    Index,
    Integer,
    String,
    Text,
    UniqueConstraint,
    text,
)
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, UTCDateTime, utcnow
from app.sessions.kinds import Condition, Scenario, Status

# Paper 001's groups (Exp3 against random selection) and paper 002's (C1 explicit, C2 implicit,
# C3 combined feedback).
TUTOR_CONDITIONS = ("personalised", "random")
COMPANION_CONDITIONS = ("explicit", "implicit", "combined")


def _one_of(column: str, values: list[str]) -> str:
    return f"{column} IN (" + ", ".join(f"'{v}'" for v in values) + ")"


# Statuses of a session that is (about to be) live: a participant is in at most one at a time.
LIVE_STATUSES = (Status.PENDING.value, Status.RUNNING.value)
_LIVE = text("status IN (" + ", ".join(f"'{s}'" for s in LIVE_STATUSES) + ")")


class Session(Base):
    __tablename__ = "session"
    __table_args__ = (
        # One live session per participant, whatever the scenario, held by the database: the
        # in-memory checks of each process cannot see a start racing in another socket or
        # process (ten kiosks starting one participant at once made ten sessions).
        Index(
            "uq_session_one_live_per_participant",
            "participant_id",
            unique=True,
            sqlite_where=_LIVE,
            postgresql_where=_LIVE,
        ),
        CheckConstraint(
            _one_of("condition", [*Condition, *TUTOR_CONDITIONS, *COMPANION_CONDITIONS]),
            name="condition_known",
        ),
        CheckConstraint(_one_of("status", list(Status)), name="status_known"),
        CheckConstraint(_one_of("scenario", list(Scenario)), name="scenario_known"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    participant_id: Mapped[int] = mapped_column(
        ForeignKey("participant.id", ondelete="RESTRICT"), index=True
    )
    scenario: Mapped[str] = mapped_column(
        String(16), default=Scenario.C25K.value, server_default=Scenario.C25K.value
    )
    # A C25K session runs one programme run; a nonogram session has none.
    programme_run_id: Mapped[int | None] = mapped_column(
        ForeignKey("programme_run.id"), nullable=True
    )
    condition: Mapped[str] = mapped_column(String(16))
    study_id: Mapped[int | None] = mapped_column(
        ForeignKey("study.id", ondelete="SET NULL"), nullable=True, index=True
    )
    status: Mapped[str] = mapped_column(String(16), default=Status.PENDING.value)
    started_at: Mapped[datetime | None] = mapped_column(UTCDateTime(), nullable=True)
    ended_at: Mapped[datetime | None] = mapped_column(UTCDateTime(), nullable=True)
    end_reason: Mapped[str | None] = mapped_column(Text, nullable=True)
    summary: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)


class SessionEvent(Base):
    """One entry of a session's log; `seq` rises by one per session, from 1."""

    __tablename__ = "session_event"
    __table_args__ = (
        UniqueConstraint("session_id", "seq"),
        CheckConstraint("seq >= 1", name="seq_positive"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    session_id: Mapped[int] = mapped_column(ForeignKey("session.id", ondelete="CASCADE"))
    seq: Mapped[int] = mapped_column(Integer)
    at: Mapped[datetime] = mapped_column(UTCDateTime())
    type: Mapped[str] = mapped_column(String(64))
    payload: Mapped[dict[str, Any]] = mapped_column(JSON)


class SessionLease(Base):
    """Which server process runs a live session, until when (several processes: issue 12).

    The owner renews it every second; a lease left to expire means its process died, and
    another process takes the session over (compare-and-set on `expires_at`). `epoch` counts
    the owners it has had: every write of the session checks it in its own transaction, so a
    process that lost the lease while it stalled writes nothing more (app/sessions/leases.py)."""

    __tablename__ = "session_lease"

    session_id: Mapped[int] = mapped_column(
        ForeignKey("session.id", ondelete="CASCADE"), primary_key=True
    )
    owner: Mapped[str] = mapped_column(String(64))
    expires_at: Mapped[datetime] = mapped_column(UTCDateTime())
    epoch: Mapped[int] = mapped_column(Integer, default=1, server_default=text("1"))
