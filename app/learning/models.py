"""Training instances: the stored {state, label, reward} tuples a learner is rebuilt from."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import JSON, Boolean, CheckConstraint, ForeignKey, Integer, String, false
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, UTCDateTime, utcnow


class TrainingInstance(Base):
    __tablename__ = "training_instance"
    __table_args__ = (
        # Algorithm 1: +1 initiated or accepted, 0 passively accepted, -1 refused.
        CheckConstraint("reward IN (-1, 0, 1)", name="reward_known"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    session_id: Mapped[int | None] = mapped_column(
        ForeignKey("session.id", ondelete="SET NULL"), nullable=True, index=True
    )
    event_id: Mapped[int | None] = mapped_column(
        ForeignKey("session_event.id", ondelete="SET NULL"), nullable=True
    )
    # Which learner of the dual learner the instance trains: "style" or "action_type".
    learner: Mapped[str] = mapped_column(String(32))
    label: Mapped[str] = mapped_column(String(32))
    reward: Mapped[int] = mapped_column(Integer)
    # The full state in the schema's order; None where the input was missing.
    state: Mapped[list[float | None]] = mapped_column(JSON)
    feature_schema_version: Mapped[int] = mapped_column(Integer)
    # Undone by the instructor: kept in the log, left out of every rebuild.
    revoked: Mapped[bool] = mapped_column(Boolean, default=False, server_default=false())
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
