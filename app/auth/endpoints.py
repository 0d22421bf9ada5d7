"""POST /api/auth/login (OAuth2 password flow) and GET /api/auth/me."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, HTTPException, status
from fastapi.security import OAuth2PasswordRequestForm

from app.auth import service, tokens
from app.auth.deps import StaffDep
from app.auth.schemas import StaffOut, Token
from app.deps import DbDep, SettingsDep

router = APIRouter(prefix="/api/auth", tags=["auth"])


@router.post("/login")
async def login(
    form: Annotated[OAuth2PasswordRequestForm, Depends()], db: DbDep, settings: SettingsDep
) -> Token:
    account = await service.authenticate(db, email=form.username, password=form.password)
    if account is None:
        raise HTTPException(
            status.HTTP_401_UNAUTHORIZED,
            detail="wrong email or password",
            headers={"WWW-Authenticate": "Bearer"},
        )
    token = tokens.issue(
        staff_id=account.id,
        role=account.role,
        secret=settings.auth.secret_key,
        minutes=settings.auth.token_minutes,
    )
    return Token(access_token=token)


@router.get("/me")
async def me(staff: StaffDep) -> StaffOut:
    return StaffOut.model_validate(staff)
