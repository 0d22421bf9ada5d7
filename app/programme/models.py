"""Programme runs (week, run number) and their ordered segments."""

from __future__ import annotations

from sqlalchemy import CheckConstraint, ForeignKey, Integer, String, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column, relationship

from app.db import Base

SEGMENT_KINDS = ("warmup", "walk", "run", "cooldown")


class ProgrammeRun(Base):
    __tablename__ = "programme_run"
    __table_args__ = (
        UniqueConstraint("week", "run"),
        UniqueConstraint("position"),
        CheckConstraint("week >= 1", name="week_positive"),
        CheckConstraint("run >= 1", name="run_positive"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    week: Mapped[int] = mapped_column(Integer)
    run: Mapped[int] = mapped_column(Integer)
    # 1-based place in the programme (week 1 run 1 is 1, week 9 run 3 is 27).
    position: Mapped[int] = mapped_column(Integer)

    segments: Mapped[list[ProgrammeSegment]] = relationship(
        back_populates="programme_run",
        order_by="ProgrammeSegment.position",
        lazy="raise",
        cascade="all, delete-orphan",
    )


class ProgrammeSegment(Base):
    __tablename__ = "programme_segment"
    __table_args__ = (
        UniqueConstraint("programme_run_id", "position"),
        CheckConstraint(
            "kind IN (" + ", ".join(f"'{k}'" for k in SEGMENT_KINDS) + ")", name="kind_known"
        ),
        CheckConstraint("seconds > 0", name="seconds_positive"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    programme_run_id: Mapped[int] = mapped_column(
        ForeignKey("programme_run.id", ondelete="CASCADE")
    )
    position: Mapped[int] = mapped_column(Integer)
    kind: Mapped[str] = mapped_column(String(16))
    seconds: Mapped[int] = mapped_column(Integer)

    programme_run: Mapped[ProgrammeRun] = relationship(back_populates="segments", lazy="raise")
