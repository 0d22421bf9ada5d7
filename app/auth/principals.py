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
from collections.abc import Callable, Collection, Iterable, Sequence
from dataclasses import dataclass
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


async def _read(
    db: AsyncSession, staff_ids: Collection[int], device_ids: Collection[int]
) -> tuple[dict[int, tuple[str, str]], dict[int, str]]:
    """The accounts' (token key, role) and the devices' token hashes: one read of each."""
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
    return accounts, devices


def _ids(connections: Iterable[Connection]) -> tuple[set[int], set[int]]:
    staff_ids: set[int] = set()
    device_ids: set[int] = set()
    for c in connections:
        if c.staff_id is not None:
            staff_ids.add(c.staff_id)
        elif c.device_id is not None:
            device_ids.add(c.device_id)
    return staff_ids, device_ids


async def verdicts(db: AsyncSession, connections: Sequence[Connection]) -> list[Close | None]:
    """Why each connection's authority has ended, or None while it holds: one read of the
    staff accounts and one of the devices, whatever the number of sockets."""
    now = time.time()
    accounts, devices = await _read(db, *_ids(connections))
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


@dataclass(frozen=True)
class Snapshot:
    """What one round read: every principal of this process's sockets at the time, and when
    the read began (monotonic: a change committed after that may be missing from it)."""

    read_at: float
    staff_ids: frozenset[int]
    device_ids: frozenset[int]
    accounts: dict[int, tuple[str, str]]
    devices: dict[int, str]

    def covers(self, connection: Connection) -> bool:
        if connection.staff_id is not None:
            return connection.staff_id in self.staff_ids
        return connection.device_id is None or connection.device_id in self.device_ids

    def verdict(self, connection: Connection) -> Close | None:
        return _verdict(connection, now=time.time(), accounts=self.accounts, devices=self.devices)


class Rounds:
    """The due re-checks of this process's sockets, answered from one read of every principal
    the process holds, at most every `CHECK_S` (issue 35). A socket due a re-check is answered
    from the newest round if that round began at most `CHECK_S` before it asked and read its
    principal; otherwise it waits for a round (begun after it asked, or under way and reading
    its principal). So each answer is at most `CHECK_S` old, as the rule asks, and the process
    makes about one pair of reads a second, not one per turn of the loop that had a socket due
    (issue 24's rounds: at 100 sessions they were 10% of the loop and most of its database
    trips, since the sensors' readings fall due all through the second)."""

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self.clock = clock
        self.snapshot: Snapshot | None = None
        self._round: asyncio.Task[Snapshot] | None = None
        self._asking: list[Connection] | None = None  # what the round not yet begun reads for

    async def verdict(
        self,
        sessionmaker: async_sessionmaker[AsyncSession],
        connection: Connection,
        *,
        among: Iterable[Connection] = (),
    ) -> tuple[Close | None, float]:
        """Why the connection's authority ended (or None), and when the answer was read
        (monotonic). `among`: the other sockets a new round should read for as well."""
        asked = self.clock()
        while True:
            snapshot = self.snapshot
            if (
                snapshot is not None
                and snapshot.read_at >= asked - CHECK_S
                and snapshot.covers(connection)
            ):
                return snapshot.verdict(connection), snapshot.read_at
            under_way = self._round
            if under_way is None or under_way.done():
                self._asking = [connection, *among]
                under_way = self._round = asyncio.create_task(
                    self._read(sessionmaker), name="principal rounds"
                )
            elif self._asking is not None:  # not begun yet: it reads this socket's too
                self._asking.append(connection)
            # A failed read: each asker learns it. A round under way that does not read this
            # socket's principal is followed by one that does (this socket starts it).
            await asyncio.shield(under_way)

    async def _read(self, sessionmaker: async_sessionmaker[AsyncSession]) -> Snapshot:
        await asyncio.sleep(0)  # the sockets asking in this turn of the loop share it
        connections, self._asking = self._asking or [], None
        read_at = self.clock()
        staff_ids, device_ids = _ids(connections)
        async with sessionmaker() as db:
            accounts, devices = await _read(db, staff_ids, device_ids)
        snapshot = Snapshot(read_at, frozenset(staff_ids), frozenset(device_ids), accounts, devices)
        if self.snapshot is None or self.snapshot.read_at < read_at:
            self.snapshot = snapshot
        return snapshot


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
    ended, read_at = await known.rounds.verdict(
        context.state[SESSIONMAKER], connection, among=known.checked
    )
    if ended is None:
        known.checked[connection] = read_at
        return
    known.checked.pop(connection, None)
    connection.close(ended.code, ended.reason)
    raise CommandError("unauthorized", ended.reason)


async def sweep(app: Any) -> int:
    """Re-check every socket of this process that has a principal; close those that lost it."""
    known = principals(app).checked
    connections = list(known.keys())
    now = time.monotonic()  # before the read: a change after it may be missing from it
    async with AppState(app)[SESSIONMAKER]() as db:
        found = await verdicts(db, connections)
    closed = 0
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
