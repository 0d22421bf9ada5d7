"""Devices: register one (its token is shown once) and recognise its token."""

from __future__ import annotations

import hashlib
import secrets

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession

from app.kit.roles import DeviceKind
from app.sensors.models import Device


def _hash(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


async def add_device(
    session: AsyncSession, *, name: str, role: str = DeviceKind.SENSOR
) -> tuple[Device, str]:
    """A new device and its token (only its hash is stored)."""
    if await session.scalar(select(Device.id).where(Device.name == name)) is not None:
        raise ValueError(f"a device called {name!r} exists already")
    token = secrets.token_urlsafe(32)
    device = Device(name=name, token_hash=_hash(token), role=role)
    session.add(device)
    await session.flush()
    return device, token


async def device_for(session: AsyncSession, *, token: str) -> Device | None:
    """The device this token belongs to, or None."""
    return await session.scalar(select(Device).where(Device.token_hash == _hash(token)))


async def revoke_device(session: AsyncSession, *, name: str) -> Device | None:
    """Delete the device called `name` (its token with it); None if there is none."""
    device = await session.scalar(select(Device).where(Device.name == name))
    if device is not None:
        await session.delete(device)
        await session.flush()
    return device
