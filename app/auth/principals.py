"""Who a websocket speaks for, and whether it still may: authority is re-checked, not assumed.

A socket authenticates once, but its token expires, its account's role changes, the account is
removed, a device is revoked. Every command that needs a role re-checks the connection's
principal first (the token's expiry each time, the database at most every `CHECK_S`), and every
`SWEEP_S` the sockets of this process are re-checked even when idle, since they still receive
live events. A socket whose authority ended is closed: 4001 when the token expired, 4003 when
the account or device changed or went. The CLI runs in another process, so its changes reach
open sockets through the database, within `SWEEP_S`; there is no Redis broadcast of them.
"""

from __future__ import annotations

import asyncio
import logging
import time
import weakref
from typing import Any

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession

from app.auth.models import StaffAccount
from app.auth.tokens import TokenClaims
from app.deps import SESSIONMAKER
from app.kit.state import AppState, HasState, Key
from app.realtime.connection import REVOKED_CLOSE, UNAUTHENTICATED_CLOSE, Close, Connection
from app.realtime.protocol import CommandError, Context, RelayConnection
from app.sensors.models import Device

log = logging.getLogger("insitu.auth")
# A change made by another process (`insitu staff role`) holds from the next command at most a
# second later: one primary-key read per second per socket, whatever the command rate.
CHECK_S = 1.0
# Idle sockets (a tablet that only watches) are re-checked every 5 s: a removed instructor sees
# at most 5 s more of a live session.
SWEEP_S = 5.0

EXPIRED = "the token expired: sign in again"
WITHDRAWN = "the account was changed or removed: sign in again"
REVOKED = "this device was revoked: pair it again"


async def staff_for(db: AsyncSession, claims: TokenClaims | None) -> StaffAccount | None:
    """The account a token's claims speak for, if the token is still its account's."""
    if claims is None:
        return None
    account = await db.get(StaffAccount, claims.staff_id)
    if account is None or account.token_key != claims.key or account.role != claims.role:
        return None
    return account


class Principals:
    """This process's sockets that carry a principal, with when each was last checked."""

    def __init__(self) -> None:
        self.checked: weakref.WeakKeyDictionary[Connection, float] = weakref.WeakKeyDictionary()


PRINCIPALS: Key[Principals] = Key("principals")


def principals(app: HasState) -> Principals:
    return AppState(app).setdefault(PRINCIPALS, Principals)


def forget(app: Any, connection: Connection) -> None:
    connection.role = connection.staff_id = connection.device_id = None
    connection.expires_at = connection.token_key = None
    principals(app).checked.pop(connection, None)


def bind_staff(
    app: Any, connection: Connection, account: StaffAccount, claims: TokenClaims
) -> None:
    connection.role, connection.staff_id = account.role, account.id
    connection.expires_at, connection.token_key = claims.expires_at, account.token_key
    principals(app).checked[connection] = time.monotonic()


def bind_device(app: Any, connection: Connection, device: Device, role: str) -> None:
    connection.role, connection.device_id = role, device.id
    connection.token_key = device.token_hash  # not the id alone: ids are reused on SQLite
    principals(app).checked[connection] = time.monotonic()


async def verdict(db: AsyncSession, connection: Connection) -> Close | None:
    """Why this connection's authority has ended, or None while it holds."""
    if connection.staff_id is not None:
        if connection.expires_at is not None and connection.expires_at <= time.time():
            return Close(UNAUTHENTICATED_CLOSE, EXPIRED)
        account = await db.get(StaffAccount, connection.staff_id, populate_existing=True)
        if account is None or account.token_key != connection.token_key:
            return Close(REVOKED_CLOSE, WITHDRAWN)
        if account.role != connection.role:
            return Close(REVOKED_CLOSE, WITHDRAWN)
    elif connection.device_id is not None:
        found = await db.scalar(
            select(Device.id).where(
                Device.id == connection.device_id, Device.token_hash == connection.token_key
            )
        )
        if found is None:
            return Close(REVOKED_CLOSE, REVOKED)
    return None


async def recheck(context: Context) -> None:
    """The registry's guard: refuse the command and close the socket once authority ended."""
    connection = context.connection
    if isinstance(connection, RelayConnection):  # its own process checked it
        return
    known = principals(context.app).checked
    last = known.get(connection)
    if last is None:
        return  # no principal to re-check: an open kiosk or robot page, or not signed in
    expired = connection.expires_at is not None and connection.expires_at <= time.time()
    now = time.monotonic()
    if not expired and now - last < CHECK_S:
        return
    async with context.state[SESSIONMAKER]() as db:
        ended = await verdict(db, connection)
    if ended is None:
        known[connection] = now
        return
    known.pop(connection, None)
    connection.close(ended.code, ended.reason)
    raise CommandError("unauthorized", ended.reason)


async def sweep(app: Any) -> int:
    """Re-check every socket of this process that has a principal; close those that lost it."""
    known = principals(app).checked
    closed = 0
    async with AppState(app)[SESSIONMAKER]() as db:
        for connection in list(known.keys()):
            ended = await verdict(db, connection)
            if ended is None:
                known[connection] = time.monotonic()
                continue
            known.pop(connection, None)
            connection.close(ended.code, ended.reason)
            closed += 1
    return closed


async def watch(app: Any, stopping: asyncio.Event) -> None:
    """Sweep every `SWEEP_S` until the app stops; a failed round is logged and the next goes on."""
    while not stopping.is_set():
        try:
            await asyncio.wait_for(stopping.wait(), SWEEP_S)
            return
        except TimeoutError:
            pass
        try:
            await sweep(app)
        except Exception:  # a database hiccup must not end the watch
            log.exception("re-checking the sockets' authority failed")
