"""The participant table: a pseudonymous code, what the kiosk shows, and the user record."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import CheckConstraint, Float, Integer, String
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, UTCDateTime, utcnow

# Table III's static features, each normalised to [0,1].
UNIT_FEATURES = (
    "extroversion",
    "agreeableness",
    "conscientiousness",
    "emotional_stability",
    "openness",
    "activity_level",
    "elaboration_self",
    "elaboration_expert",
)


class Participant(Base):
    __tablename__ = "participant"
    __table_args__ = (
        *(
            CheckConstraint(f"{name} >= 0 AND {name} <= 1", name=f"{name}_unit")
            for name in UNIT_FEATURES
        ),
        CheckConstraint(
            "resting_heart_rate >= 25 AND resting_heart_rate <= 150", name="resting_hr"
        ),
        CheckConstraint("time_on_programme_s >= 0", name="time_on_programme"),
        CheckConstraint("runs_completed >= 0", name="runs_completed"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    code: Mapped[str] = mapped_column(String(32), unique=True)
    display_name: Mapped[str] = mapped_column(String(64))
    icon: Mapped[str] = mapped_column(String(32))

    # Static user record, collected before the programme (Table III); None: not known, and
    # the state leaves the feature out as it does a missing reading (issue 33, item 12).
    extroversion: Mapped[float | None] = mapped_column(Float, nullable=True)
    agreeableness: Mapped[float | None] = mapped_column(Float, nullable=True)
    conscientiousness: Mapped[float | None] = mapped_column(Float, nullable=True)
    emotional_stability: Mapped[float | None] = mapped_column(Float, nullable=True)
    openness: Mapped[float | None] = mapped_column(Float, nullable=True)
    activity_level: Mapped[float | None] = mapped_column(Float, nullable=True)
    elaboration_self: Mapped[float | None] = mapped_column(Float, nullable=True)
    elaboration_expert: Mapped[float | None] = mapped_column(Float, nullable=True)
    resting_heart_rate: Mapped[int | None] = mapped_column(Integer, nullable=True)

    # Dynamic user record, updated after every run (Section II.D.2: "iteratively updated").
    time_on_programme_s: Mapped[float] = mapped_column(Float, default=0.0)
    average_speed_kmh: Mapped[float | None] = mapped_column(Float, nullable=True)
    best_speed_kmh: Mapped[float | None] = mapped_column(Float, nullable=True)
    runs_completed: Mapped[int] = mapped_column(Integer, default=0)

    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow, onupdate=utcnow)
