"""A study, and who is enrolled in it with which schedule of conditions."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import JSON, ForeignKey, Integer, String, Text, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, UTCDateTime, utcnow


class Study(Base):
    __tablename__ = "study"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(120), unique=True)
    description: Mapped[str] = mapped_column(Text, default="")
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)


class Enrolment(Base):
    """A participant in a study: the condition of each of their sessions, in order (session 1
    first: the C25K session number is the position plus one)."""

    __tablename__ = "enrolment"
    __table_args__ = (UniqueConstraint("study_id", "participant_id"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    study_id: Mapped[int] = mapped_column(ForeignKey("study.id", ondelete="CASCADE"), index=True)
    participant_id: Mapped[int] = mapped_column(
        ForeignKey("participant.id", ondelete="CASCADE"), index=True
    )
    schedule: Mapped[list[str]] = mapped_column(JSON)
    label: Mapped[str | None] = mapped_column(String(32), nullable=True)  # e.g. the robot's colour
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
