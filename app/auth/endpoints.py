"""POST /api/auth/login (OAuth2 password flow) and GET /api/auth/me."""

from __future__ import annotations

import math
import time
from typing import Annotated

from fastapi import APIRouter, Depends, HTTPException, Request, status
from fastapi.security import OAuth2PasswordRequestForm

from app.auth import service, tokens
from app.auth.deps import StaffDep
from app.auth.limits import LoginLimiter, SharedLoginLimiter
from app.auth.schemas import StaffOut, Token
from app.deps import CLOCK, SETTINGS, DbDep, SettingsDep
from app.kit.state import AppState, Key
from app.realtime.keys import HUB
from app.realtime.redis_hub import RedisHub

router = APIRouter(prefix="/api/auth", tags=["auth"])


LOGIN_LIMITER: Key[LoginLimiter | SharedLoginLimiter] = Key("login_limiter")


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


@router.post("/login", responses={429: {"description": "too many failed sign-ins"}})
async def login(
    form: Annotated[OAuth2PasswordRequestForm, Depends()],
    request: Request,
    db: DbDep,
    settings: SettingsDep,
) -> Token:
    limiter = _limiter(request)
    address = request.client.host if request.client else "unknown"
    wait = await limiter.retry_after(email=form.username, address=address)
    if wait is not None:
        raise HTTPException(
            status.HTTP_429_TOO_MANY_REQUESTS,
            detail="too many failed sign-ins: try again shortly",
            headers={"Retry-After": str(max(1, math.ceil(wait)))},
        )
    account = await service.authenticate(db, email=form.username, password=form.password)
    if account is None:
        await limiter.failed(email=form.username, address=address)
        raise HTTPException(
            status.HTTP_401_UNAUTHORIZED,
            detail="wrong email or password",
            headers={"WWW-Authenticate": "Bearer"},
        )
    await limiter.succeeded(email=form.username)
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
