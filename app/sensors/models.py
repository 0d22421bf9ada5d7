"""Devices: sensors, paired kiosks and robot adapters; a name, a role and the hash of the token
they authenticate with."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import CheckConstraint, Integer, String
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, UTCDateTime, utcnow
from app.kit.roles import DeviceKind

NAME_MAX = 64  # characters of a device's name: "kiosk treadmill 2", with room to spare


class Device(Base):
    __tablename__ = "device"
    __table_args__ = (
        CheckConstraint(
            "role IN (" + ", ".join(f"'{k.value}'" for k in DeviceKind) + ")", name="role_known"
        ),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(NAME_MAX), unique=True)
    # SHA-256 of a 256-bit random token: a fast hash is enough for a secret nobody can guess.
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    # What the token may do: post readings (sensor), be a participant's screen (kiosk), or act
    # out a robot's commands (robot).
    role: Mapped[str] = mapped_column(
        String(16), default=DeviceKind.SENSOR.value, server_default=DeviceKind.SENSOR.value
    )
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
