"""`insitu staff add|role|remove` and `insitu device add|revoke`: accounts and device tokens."""

from __future__ import annotations

import argparse
import asyncio
import getpass
import sys
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from sqlalchemy.ext.asyncio import AsyncSession

from app import migrate
from app.auth import service as staff
from app.db import create_engine, create_sessionmaker, transaction
from app.kit.roles import DeviceKind, Role
from app.settings import Settings, get_settings


def _migrated() -> Settings:
    settings = get_settings()
    migrate.upgrade(settings.database_url)
    return settings


@asynccontextmanager
async def _transaction(settings: Settings) -> AsyncIterator[AsyncSession]:
    """One transaction on the configured database, its engine disposed after."""
    engine = create_engine(settings.database_url)
    try:
        async with transaction(create_sessionmaker(engine)) as session:
            yield session
    finally:
        await engine.dispose()


async def _add_staff(settings: Settings, *, email: str, password: str, role: Role) -> int:
    async with _transaction(settings) as session:
        account = await staff.create_staff(session, email=email, password=password, role=role)
    print(f"created {account.role} {account.email} (id {account.id})")
    return 0


def staff_add(args: argparse.Namespace) -> int:
    settings = _migrated()
    password = args.password if args.password is not None else getpass.getpass("password: ")
    try:
        return asyncio.run(
            _add_staff(settings, email=args.email, password=password, role=Role(args.role))
        )
    except staff.StaffError as error:
        print(f"insitu staff add: {error}", file=sys.stderr)
        return 2


async def _change_staff(settings: Settings, *, email: str, role: Role | None) -> int:
    """Remove the account (role None) or give it another role; its tokens end either way."""
    async with _transaction(settings) as session:
        if role is None:
            account = await staff.remove_staff(session, email=email)
            print(f"removed {account.role} {account.email}; its tokens no longer work")
        else:
            account = await staff.set_role(session, email=email, role=role)
            print(f"{account.email} is now {account.role}; it signs in again")
    return 0


def staff_change(args: argparse.Namespace) -> int:
    settings = _migrated()
    role = None if args.staff_command == "remove" else Role(args.role)
    try:
        return asyncio.run(_change_staff(settings, email=args.email, role=role))
    except staff.StaffError as error:
        print(f"insitu staff {args.staff_command}: {error}", file=sys.stderr)
        return 2


async def _add_device(settings: Settings, *, name: str, role: str = DeviceKind.SENSOR) -> None:
    from app.sensors import service as sensors

    async with _transaction(settings) as session:
        device, token = await sensors.add_device(session, name=name, role=role)
    print(f"{device.role} device {device.name} (id {device.id}); its token, shown only now:")
    print(token)


def device_add(args: argparse.Namespace) -> int:
    settings = _migrated()
    try:
        asyncio.run(_add_device(settings, name=args.name, role=args.role))
    except ValueError as error:
        print(f"insitu device add: {error}", file=sys.stderr)
        return 2
    return 0


async def _revoke_device(settings: Settings, *, name: str) -> int:
    from app.sensors import service as sensors

    async with _transaction(settings) as session:
        device = await sensors.revoke_device(session, name=name)
    if device is None:
        print(f"insitu device revoke: no device called {name!r}", file=sys.stderr)
        return 2
    print(f"revoked {device.role} device {device.name}; its token no longer works")
    return 0


def device_revoke(args: argparse.Namespace) -> int:
    return asyncio.run(_revoke_device(_migrated(), name=args.name))
