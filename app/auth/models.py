"""Staff accounts: instructors, researchers and admins, with argon2-hashed passwords."""

from __future__ import annotations

import secrets
from datetime import datetime

from sqlalchemy import CheckConstraint, Integer, String
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, UTCDateTime, utcnow
from app.kit.roles import Role as Role  # the account's role, named here for its importers


def new_token_key() -> str:
    """128 random bits: a fresh key for an account's tokens."""
    return secrets.token_hex(16)


class StaffAccount(Base):
    __tablename__ = "staff_account"
    __table_args__ = (
        CheckConstraint(
            "role IN (" + ", ".join(f"'{r.value}'" for r in Role) + ")", name="role_known"
        ),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    email: Mapped[str] = mapped_column(String(254), unique=True)
    password_hash: Mapped[str] = mapped_column(String(255))
    role: Mapped[str] = mapped_column(String(16))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    # Every token carries this key and is valid only while it matches: a new role or removing
    # the account ends its tokens, and an id reused on SQLite cannot take over an old token.
    token_key: Mapped[str] = mapped_column(String(32), default=new_token_key, server_default="")
