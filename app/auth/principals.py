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
from collections.abc import Sequence
from typing import Any

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.auth.models import StaffAccount
from app.auth.tokens import TokenClaims
from app.deps import SESSIONMAKER, SETTINGS
from app.kit.state import AppState, HasState, Key
from app.realtime.connection import (
    REVOKED_CLOSE,
    TOO_MANY_CLOSE,
    UNAUTHENTICATED_CLOSE,
    Close,
    Connection,
)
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
    """This process's sockets that carry a principal, with when each was last checked, and
    each principal's sockets (to cap them)."""

    def __init__(self) -> None:
        self.checked: weakref.WeakKeyDictionary[Connection, float] = weakref.WeakKeyDictionary()
        self.rounds = Rounds()
        self.sockets: dict[tuple[str, int], weakref.WeakSet[Connection]] = {}

    def admit(self, connection: Connection, principal: tuple[str, int], *, limit: int) -> None:
        """Count the socket as the principal's, unless it has `limit` open ones already: then
        close it (4029) and refuse. Closed sockets are let go as they are counted."""
        held = self.sockets.setdefault(principal, weakref.WeakSet())
        for other in list(held):
            if not other.open:
                held.discard(other)
        if len(held) >= limit:
            reason = f"{limit} sockets are open for this {principal[0]} already: close one"
            connection.close(TOO_MANY_CLOSE, reason)
            raise CommandError("too_many_sockets", reason)
        held.add(connection)

    def let_go(self, connection: Connection) -> None:
        principal = _principal(connection)
        if principal is not None and principal in self.sockets:
            self.sockets[principal].discard(connection)


def _principal(connection: Connection) -> tuple[str, int] | None:
    if connection.staff_id is not None:
        return ("account", connection.staff_id)
    if connection.device_id is not None:
        return ("device", connection.device_id)
    return None


PRINCIPALS: Key[Principals] = Key("principals")


def principals(app: HasState) -> Principals:
    return AppState(app).setdefault(PRINCIPALS, Principals)


def forget(app: Any, connection: Connection) -> None:
    known = principals(app)
    known.let_go(connection)
    connection.role = connection.staff_id = connection.device_id = None
    connection.expires_at = connection.token_key = None
    known.checked.pop(connection, None)


def _limit(app: Any) -> int:
    return AppState(app)[SETTINGS].auth.sockets_per_principal


def bind_staff(
    app: Any, connection: Connection, account: StaffAccount, claims: TokenClaims
) -> None:
    """The socket speaks for the account (refused past its sockets per principal)."""
    principals(app).admit(connection, ("account", account.id), limit=_limit(app))
    connection.role, connection.staff_id = account.role, account.id
    connection.expires_at, connection.token_key = claims.expires_at, account.token_key
    principals(app).checked[connection] = time.monotonic()


def bind_device(app: Any, connection: Connection, device: Device, role: str) -> None:
    """The socket speaks for the device (refused past its sockets per principal)."""
    principals(app).admit(connection, ("device", device.id), limit=_limit(app))
    connection.role, connection.device_id = role, device.id
    connection.token_key = device.token_hash  # not the id alone: ids are reused on SQLite
    principals(app).checked[connection] = time.monotonic()


async def verdicts(db: AsyncSession, connections: Sequence[Connection]) -> list[Close | None]:
    """Why each connection's authority has ended, or None while it holds: one read of the
    staff accounts and one of the devices, whatever the number of sockets."""
    now = time.time()
    staff_ids = {c.staff_id for c in connections if c.staff_id is not None}
    device_ids = {c.device_id for c in connections if c.staff_id is None and c.device_id}
    accounts: dict[int, tuple[str, str]] = {}
    if staff_ids:
        rows = await db.execute(
            select(StaffAccount.id, StaffAccount.token_key, StaffAccount.role).where(
                StaffAccount.id.in_(staff_ids)
            )
        )
        accounts = {found: (key, role) for found, key, role in rows}
    devices: dict[int, str] = {}
    if device_ids:
        held = await db.execute(
            select(Device.id, Device.token_hash).where(Device.id.in_(device_ids))
        )
        devices = {found: token_hash for found, token_hash in held}
    return [_verdict(c, now=now, accounts=accounts, devices=devices) for c in connections]


def _verdict(
    connection: Connection,
    *,
    now: float,
    accounts: dict[int, tuple[str, str]],
    devices: dict[int, str],
) -> Close | None:
    if connection.staff_id is not None:
        if connection.expires_at is not None and connection.expires_at <= now:
            return Close(UNAUTHENTICATED_CLOSE, EXPIRED)
        if accounts.get(connection.staff_id) != (connection.token_key, connection.role):
            return Close(REVOKED_CLOSE, WITHDRAWN)
    # a device: not the id alone (ids are reused on SQLite), the token's hash must match too
    elif (
        connection.device_id is not None
        and devices.get(connection.device_id) != connection.token_key
    ):
        return Close(REVOKED_CLOSE, REVOKED)
    return None


class Rounds:
    """The due re-checks of this process's sockets, answered together: every socket that asks
    while a round's reads are under way waits for the next round, so each answer is read from
    the database after it was asked (issue 24: one read per socket per second, each in its own
    database session, was 16% of the server's loop at 100 sessions)."""

    def __init__(self) -> None:
        self._asked: dict[Connection, asyncio.Future[Close | None]] = {}
        self._task: asyncio.Task[None] | None = None

    async def verdict(
        self, sessionmaker: async_sessionmaker[AsyncSession], connection: Connection
    ) -> Close | None:
        future = self._asked.get(connection)
        if future is None:
            future = self._asked[connection] = asyncio.get_running_loop().create_future()
        if self._task is None or self._task.done():
            self._task = asyncio.create_task(self._rounds(sessionmaker), name="principal rounds")
        return await asyncio.shield(future)

    async def _rounds(self, sessionmaker: async_sessionmaker[AsyncSession]) -> None:
        await asyncio.sleep(0)  # the sockets asking in this turn of the loop share the first
        while self._asked:
            asked, self._asked = self._asked, {}
            try:
                async with sessionmaker() as db:
                    found = await verdicts(db, list(asked))
            except Exception as error:  # each asker learns it; the next round tries again
                for future in asked.values():
                    if not future.done():
                        future.set_exception(error)
                continue
            for future, ended in zip(asked.values(), found, strict=True):
                if not future.done():
                    future.set_result(ended)


async def recheck(context: Context) -> None:
    """The registry's guard: refuse the command and close the socket once authority ended."""
    connection = context.connection
    if isinstance(connection, RelayConnection):  # its own process checked it
        return
    known = principals(context.app)
    last = known.checked.get(connection)
    if last is None:
        return  # no principal to re-check: an open kiosk or robot page, or not signed in
    expired = connection.expires_at is not None and connection.expires_at <= time.time()
    now = time.monotonic()
    if not expired and now - last < CHECK_S:
        return
    ended = await known.rounds.verdict(context.state[SESSIONMAKER], connection)
    if ended is None:
        known.checked[connection] = now
        return
    known.checked.pop(connection, None)
    connection.close(ended.code, ended.reason)
    raise CommandError("unauthorized", ended.reason)


async def sweep(app: Any) -> int:
    """Re-check every socket of this process that has a principal; close those that lost it."""
    known = principals(app).checked
    connections = list(known.keys())
    async with AppState(app)[SESSIONMAKER]() as db:
        found = await verdicts(db, connections)
    closed = 0
    now = time.monotonic()
    for connection, ended in zip(connections, found, strict=True):
        if ended is None:
            if connection in known:  # not let go meanwhile
                known[connection] = now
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
