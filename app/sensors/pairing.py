"""Pairing a kiosk screen or a robot adapter: staff ask for a short code, the device enters it
once and receives its own token. Codes are single-use and expire after ten minutes.

Guessing is limited per address and per code, never for everyone: an address with five wrong
codes in a minute waits for the rest of that minute (others pair on), and a code outlives at most
`GUESSES_PER_CODE` wrong guesses from all addresses together, then it is void and staff ask
for a new one. With one code out, a spread-out attacker wins with odds 100 in 10^6."""

from __future__ import annotations

import secrets
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Annotated, Literal

from fastapi import APIRouter, HTTPException, Request, status
from pydantic import BaseModel, Field

from app.auth.deps import InstructorDep
from app.auth.limits import LoginLimiter
from app.deps import DbDep
from app.sensors import service

CODE_S = 600.0  # a pairing code lives ten minutes
WRONG_PER_ADDRESS = 5  # wrong codes per address per minute: a person mistypes once or twice
GUESSES_PER_CODE = 100  # wrong guesses a live code survives: odds 10^-4 of being hit first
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

    def blocked(self, address: str) -> bool:
        return self.guesses.retry_after(email=f"pairing {address}", address=address) is not None

    def wrong(self, address: str) -> None:
        """A wrong code from `address`: it counts against the address and every live code."""
        self.guesses.failed(email=f"pairing {address}", address=address)
        for code, pending in list(self.codes.items()):
            pending.wrong_guesses += 1
            if pending.wrong_guesses >= GUESSES_PER_CODE:
                del self.codes[code]  # too many tries at it: void, staff ask for another

    def issue(self, *, name: str, role: str) -> str:
        now = self.clock()
        self.codes = {c: p for c, p in self.codes.items() if p.expires > now}
        code = f"{secrets.randbelow(10**6):06d}"
        while code in self.codes:
            code = f"{secrets.randbelow(10**6):06d}"
        self.codes[code] = Pending(name, role, now + CODE_S)
        return code

    def redeem(self, code: str) -> Pending | None:
        pending = self.codes.pop(code, None)
        if pending is None or pending.expires <= self.clock():
            return None
        return pending


def _codes(request: Request) -> PairingCodes:
    codes: PairingCodes | None = getattr(request.app.state, "pairing_codes", None)
    if codes is None:
        codes = request.app.state.pairing_codes = PairingCodes(request.app.state.engine.clock.now)
    return codes


class PairingRequest(BaseModel):
    name: str = Field(min_length=1, max_length=64)  # e.g. "kiosk treadmill 2"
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
        code=_codes(request).issue(name=body.name, role=body.role), expires_in_s=CODE_S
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
    if codes.blocked(address):
        raise HTTPException(
            status.HTTP_429_TOO_MANY_REQUESTS, detail="too many wrong codes: wait a minute"
        )
    pending = codes.redeem(body.code)
    if pending is None:
        codes.wrong(address)
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail="unknown or expired pairing code")
    name = pending.name
    suffix = 2
    while True:
        try:
            device, token = await service.add_device(db, name=name, role=pending.role)
            break
        except ValueError:
            name, suffix = f"{pending.name} ({suffix})", suffix + 1
    return Paired(name=device.name, role=device.role, token=token)
