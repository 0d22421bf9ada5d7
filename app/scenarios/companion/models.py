"""The initial survey of paper 002 (Section 4.3): each user's 0-5 rating of every activity.

Kept for evaluation only: the learner starts every Q-value at 5 whatever the survey says, and the
learned values are compared against these at the end.
"""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import CheckConstraint, ForeignKey, Integer, String, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, UTCDateTime, utcnow


class SurveyRating(Base):
    __tablename__ = "survey_rating"
    __table_args__ = (
        UniqueConstraint("participant_id", "activity"),
        CheckConstraint("rating >= 0 AND rating <= 5", name="rating_range"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    participant_id: Mapped[int] = mapped_column(
        ForeignKey("participant.id", ondelete="CASCADE"), index=True
    )
    activity: Mapped[str] = mapped_column(String(32))
    rating: Mapped[int] = mapped_column(Integer)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
