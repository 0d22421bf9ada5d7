"""POST /api/auth/login (OAuth2 password flow) and GET /api/auth/me."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Annotated

from fastapi import APIRouter, Depends, Form, HTTPException, Request, status

from app.auth import service, tokens
from app.auth.deps import StaffDep
from app.auth.limits import Attempt, LoginLimiter, SharedLoginLimiter
from app.auth.passwords import dummy_hash, verify_password
from app.auth.schemas import StaffOut, Token
from app.deps import CLOCK, SETTINGS, SessionmakerDep, SettingsDep
from app.kit import workers
from app.kit.gates import Busy, Gate
from app.kit.state import AppState, Key
from app.realtime.keys import HUB
from app.realtime.redis_hub import RedisHub

router = APIRouter(prefix="/api/auth", tags=["auth"])
dummy_hash()  # before the first sign-in: an unknown email costs one verification, as a known


LOGIN_LIMITER: Key[LoginLimiter | SharedLoginLimiter] = Key("login_limiter")
# argon2id costs ~190 ms of a core per sign-in, known email or not. It runs in a worker thread
# (argon2-cffi lets go of the GIL), one at a time: the gym's server has two cores and the
# live sessions keep the other; 16 may wait (~3 s) and the next gets 503 at once. A burst of
# 300 sign-ins on the loop halved the 2 Hz ticks before (issue 31); a gym signs in 5 a second.
HASHING: Key[Gate] = Key("password_hashing")
HASHES_AT_ONCE = 1
HASHES_WAITING = 16


@dataclass(frozen=True)
class SignIn:
    """The OAuth2 password flow's form (its other fields, grant_type and scope, are ignored)."""

    username: str
    password: str


async def sign_in_form(
    username: Annotated[str, Form()], password: Annotated[str, Form()]
) -> SignIn:
    """The form, read on the loop: FastAPI's `OAuth2PasswordRequestForm` is a class, so FastAPI
    makes it in its thread pool, a hop there and back per sign-in (see app/deps.py)."""
    return SignIn(username, password)


def _limiter(request: Request) -> LoginLimiter | SharedLoginLimiter:
    state = AppState(request.app)

    def make() -> LoginLimiter | SharedLoginLimiter:
        auth, hub = state[SETTINGS].auth, state[HUB]
        clock = state.get(CLOCK)  # None until the engine has started
        if isinstance(hub, RedisHub):  # several processes: one count for all of them
            return SharedLoginLimiter(
                hub.client,
                hub.prefix,
                per_email=auth.login_attempts,
                per_address=auth.login_attempts * 4,
                window_s=auth.login_window_s,
                clock=time.time if clock is None else lambda: clock.wall().timestamp(),
            )
        return LoginLimiter(
            per_email=auth.login_attempts,
            per_address=auth.login_attempts * 4,
            window_s=auth.login_window_s,
            clock=time.monotonic if clock is None else clock.now,  # injected clock
        )

    return state.setdefault(LOGIN_LIMITER, make)


@router.post(
    "/login",
    responses={
        429: {"description": "too many failed sign-ins"},
        503: {"description": "too many sign-ins at once"},
    },
)
async def login(
    form: Annotated[SignIn, Depends(sign_in_form)],
    request: Request,
    sessionmaker: SessionmakerDep,
    settings: SettingsDep,
) -> Token:
    limiter = _limiter(request)
    address = request.client.host if request.client else "unknown"
    attempt = await limiter.reserve(email=form.username, address=address)  # before any await
    if not isinstance(attempt, Attempt):
        raise HTTPException(
            status.HTTP_429_TOO_MANY_REQUESTS,
            detail="too many failed sign-ins: try again shortly",
            headers={"Retry-After": str(max(1, math.ceil(attempt)))},
        )
    # The account is read in a session of its own, closed before the hash: a pooled
    # connection is never held for argon2's time (300 sign-ins emptied the pool before).
    async with sessionmaker() as db:
        account = await service.get_by_email(db, email=form.username)
    hashing = AppState(request.app).setdefault(
        HASHING, lambda: Gate(HASHES_AT_ONCE, HASHES_WAITING)
    )
    try:
        async with hashing.enter():
            stored = account.password_hash if account else None
            ok = await workers.run_gil_free(verify_password, stored, form.password)
    except Busy:
        await limiter.release(attempt)  # not tried: not a failure either
        raise HTTPException(
            status.HTTP_503_SERVICE_UNAVAILABLE,
            detail="too many sign-ins at once: try again shortly",
            headers={"Retry-After": "1"},
        ) from None
    if account is None or not ok:
        raise HTTPException(
            status.HTTP_401_UNAUTHORIZED,
            detail="wrong email or password",
            headers={"WWW-Authenticate": "Bearer"},
        )
    await limiter.succeeded(email=form.username, attempt=attempt)
    token = tokens.issue(
        staff_id=account.id,
        role=account.role,
        key=account.token_key,
        secret=settings.auth.secret_key,
        minutes=settings.auth.token_minutes,
    )
    return Token(access_token=token)


@router.get("/me")
async def me(staff: StaffDep) -> StaffOut:
    return StaffOut.model_validate(staff)
