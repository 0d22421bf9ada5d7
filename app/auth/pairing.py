"""Pairing a kiosk screen or a robot adapter: staff ask for a short code, the device enters it
once and receives its own token. Codes are single-use and expire after ten minutes.

Guessing is limited per address and per code, never for everyone: an address with five wrong
codes in a minute waits for the rest of that minute (others pair on), and a code outlives at most
`GUESSES_PER_CODE` wrong guesses from all addresses together, then it is void and staff ask
for a new one. With one code out, a spread-out attacker wins with odds 100 in 10^6.

Several processes (APP_REDIS_URL) keep the codes and the counts in Redis (`SharedPairingCodes`):
a code asked for on one replica is typed on a kiosk whose request the proxy sends to another."""

from __future__ import annotations

import math
import secrets
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Annotated, Literal

import redis.asyncio as redis
from fastapi import APIRouter, HTTPException, Request, status
from pydantic import BaseModel, Field
from sqlalchemy.exc import IntegrityError
from sqlalchemy.ext.asyncio import AsyncSession

from app.auth.deps import InstructorDep
from app.auth.limits import LoginLimiter, SharedLoginLimiter
from app.deps import CLOCK, DbDep
from app.kit.state import AppState, Key
from app.realtime.keys import HUB
from app.realtime.redis_hub import RedisHub
from app.sensors import service
from app.sensors.models import NAME_MAX, Device

CODE_S = 600.0  # a pairing code lives ten minutes
WRONG_PER_ADDRESS = 5  # wrong codes per address per minute: a person mistypes once or twice
GUESSES_PER_CODE = 100  # wrong guesses a live code survives: odds 10^-4 of being hit first
# Screens paired under one name are numbered "kiosk (2)", "kiosk (3)", ...: a lab has a few of
# each; past 100 of one name the next is refused (409), so numbering stays a bounded search.
SAME_NAME = 100
router = APIRouter(prefix="/api/devices", tags=["devices"])


@dataclass
class Pending:
    name: str
    role: str
    expires: float
    wrong_guesses: int = 0  # wrong codes tried, from anywhere, while this one was out


@dataclass
class PairingCodes:
    clock: Callable[[], float]
    codes: dict[str, Pending] = field(default_factory=dict)
    guesses: LoginLimiter = field(init=False)

    def __post_init__(self) -> None:
        self.guesses = LoginLimiter(
            per_email=WRONG_PER_ADDRESS,
            per_address=WRONG_PER_ADDRESS,
            window_s=60.0,
            clock=self.clock,
        )

    async def blocked(self, address: str) -> bool:
        wait = await self.guesses.retry_after(email=f"pairing {address}", address=address)
        return wait is not None

    async def wrong(self, address: str) -> None:
        """A wrong code from `address`: it counts against the address and every live code."""
        await self.guesses.failed(email=f"pairing {address}", address=address)
        for code, pending in list(self.codes.items()):
            pending.wrong_guesses += 1
            if pending.wrong_guesses >= GUESSES_PER_CODE:
                del self.codes[code]  # too many tries at it: void, staff ask for another

    async def issue(self, *, name: str, role: str) -> str:
        now = self.clock()
        self.codes = {c: p for c, p in self.codes.items() if p.expires > now}
        code = f"{secrets.randbelow(10**6):06d}"
        while code in self.codes:
            code = f"{secrets.randbelow(10**6):06d}"
        self.codes[code] = Pending(name, role, now + CODE_S)
        return code

    async def redeem(self, code: str) -> Pending | None:
        pending = self.codes.pop(code, None)
        if pending is None or pending.expires <= self.clock():
            return None
        return pending

    async def restore(self, code: str, pending: Pending) -> None:
        """Put back a code whose pairing failed: it stays good until it would have expired."""
        if pending.expires > self.clock():
            self.codes[code] = pending


@dataclass
class SharedPairingCodes:
    """The same codes and counts in Redis: a code is redeemed once, by whichever process."""

    client: redis.Redis
    prefix: str
    clock: Callable[[], float] = time.time  # wall-clock seconds: the processes share no other
    guesses: SharedLoginLimiter = field(init=False)

    def __post_init__(self) -> None:
        self.guesses = SharedLoginLimiter(
            self.client,
            f"{self.prefix}:pairing",
            per_email=WRONG_PER_ADDRESS,
            per_address=WRONG_PER_ADDRESS,
            window_s=60.0,
            clock=self.clock,
        )

    def _key(self, code: str) -> str:
        return f"{self.prefix}:pairing:code:{code}"

    async def blocked(self, address: str) -> bool:
        wait = await self.guesses.retry_after(email=f"pairing {address}", address=address)
        return wait is not None

    async def wrong(self, address: str) -> None:
        """A wrong code from `address`: it counts against the address and every live code."""
        await self.guesses.failed(email=f"pairing {address}", address=address)
        async for key in self.client.scan_iter(match=self._key("*")):
            if await self.client.hincrby(key, "wrong_guesses", 1) >= GUESSES_PER_CODE:
                await self.client.delete(key)  # too many tries at it: void
            elif await self.client.hget(key, "role") is None:  # expired while counted
                await self.client.delete(key)

    async def issue(self, *, name: str, role: str) -> str:
        while True:
            code = f"{secrets.randbelow(10**6):06d}"
            fields: dict[str, str | float] = {"name": name, "expires": self.clock() + CODE_S}
            if await self.client.hsetnx(self._key(code), "role", role):  # a code not out yet
                async with self.client.pipeline(transaction=True) as pipe:
                    pipe.hset(self._key(code), mapping=fields)  # type: ignore[arg-type]
                    pipe.expire(self._key(code), math.ceil(CODE_S))
                    await pipe.execute()
                return code

    async def redeem(self, code: str) -> Pending | None:
        async with self.client.pipeline(transaction=True) as pipe:
            pipe.hgetall(self._key(code))
            pipe.delete(self._key(code))
            found, _ = await pipe.execute()
        if not found or b"name" not in found:
            return None
        pending = Pending(
            found[b"name"].decode(),
            found[b"role"].decode(),
            float(found[b"expires"]),
            int(found.get(b"wrong_guesses", 0)),
        )
        return None if pending.expires <= self.clock() else pending

    async def restore(self, code: str, pending: Pending) -> None:
        """Put back a code whose pairing failed: it stays good until it would have expired."""
        left = pending.expires - self.clock()
        if left <= 0:
            return
        fields = {
            "role": pending.role,
            "name": pending.name,
            "expires": pending.expires,
            "wrong_guesses": pending.wrong_guesses,
        }
        async with self.client.pipeline(transaction=True) as pipe:
            pipe.hset(self._key(code), mapping=fields)  # type: ignore[arg-type]
            pipe.expire(self._key(code), math.ceil(left))
            await pipe.execute()


PAIRING_CODES: Key[PairingCodes | SharedPairingCodes] = Key("pairing_codes")


def _codes(request: Request) -> PairingCodes | SharedPairingCodes:
    state = AppState(request.app)

    def make() -> PairingCodes | SharedPairingCodes:
        clock, hub = state[CLOCK], state[HUB]
        if isinstance(hub, RedisHub):
            return SharedPairingCodes(hub.client, hub.prefix, lambda: clock.wall().timestamp())
        return PairingCodes(clock.now)

    return state.setdefault(PAIRING_CODES, make)


class PairingRequest(BaseModel):
    name: str = Field(min_length=1, max_length=NAME_MAX)  # e.g. "kiosk treadmill 2"
    role: Literal["kiosk", "robot"] = "kiosk"


class PairingCode(BaseModel):
    code: str
    expires_in_s: float


class Pair(BaseModel):
    code: Annotated[str, Field(pattern=r"^\d{6}$")]


class Paired(BaseModel):
    name: str
    role: str
    token: str  # shown once: the device keeps it


@router.post("/pairing", status_code=status.HTTP_201_CREATED)
async def pairing_code(
    body: PairingRequest, request: Request, _staff: InstructorDep
) -> PairingCode:
    """A six-digit code to type on the kiosk (or robot page) being set up."""
    return PairingCode(
        code=await _codes(request).issue(name=body.name, role=body.role), expires_in_s=CODE_S
    )


@router.post(
    "/pair",
    responses={
        404: {"description": "unknown or expired code"},
        429: {"description": "too many wrong codes"},
    },
)
async def pair(body: Pair, request: Request, db: DbDep) -> Paired:
    """The device's side: a valid code becomes a device token with the role it was issued for."""
    codes = _codes(request)
    address = request.client.host if request.client else "unknown"
    if await codes.blocked(address):
        raise HTTPException(
            status.HTTP_429_TOO_MANY_REQUESTS, detail="too many wrong codes: wait a minute"
        )
    pending = await codes.redeem(body.code)
    if pending is None:
        await codes.wrong(address)
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail="unknown or expired pairing code")
    try:
        device, token = await _add(db, pending)
    except BaseException:  # a failed pairing spends no code: the screen may try it again
        await codes.restore(body.code, pending)
        raise
    return Paired(name=device.name, role=device.role, token=token)


def numbered(name: str, n: int) -> str:
    """The n-th screen paired as `name`: "kiosk (2)", cut before the number so that it fits."""
    if n == 1:
        return name
    suffix = f" ({n})"
    return name[: NAME_MAX - len(suffix)] + suffix


async def _add(db: AsyncSession, pending: Pending) -> tuple[Device, str]:
    """The device under the first free name of `name`, `name (2)`, ..."""
    for n in range(1, SAME_NAME + 1):
        try:
            async with db.begin_nested():  # a name taken meanwhile undoes this try alone
                return await service.add_device(
                    db, name=numbered(pending.name, n), role=pending.role
                )
        except (ValueError, IntegrityError):  # taken, before or by a pairing at the same time
            continue
    raise HTTPException(
        status.HTTP_409_CONFLICT,
        detail=f"{SAME_NAME} devices have this name already: pair under another",
    )
