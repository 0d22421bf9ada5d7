"""Who is asking: the bearer token's staff account, and role checks."""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from typing import Annotated

from fastapi import Depends, HTTPException, status
from fastapi.security import OAuth2PasswordBearer

from app.auth import principals, tokens
from app.auth.models import Role, StaffAccount
from app.deps import DbDep, SettingsDep

oauth2 = OAuth2PasswordBearer(tokenUrl="/api/auth/login", auto_error=False)

_UNAUTHENTICATED = HTTPException(
    status.HTTP_401_UNAUTHORIZED,
    detail="sign in first: send 'Authorization: Bearer <token>' from POST /api/auth/login",
    headers={"WWW-Authenticate": "Bearer"},
)


async def current_staff(
    token: Annotated[str | None, Depends(oauth2)], db: DbDep, settings: SettingsDep
) -> StaffAccount:
    """The signed-in staff account; 401 without a valid token."""
    if token is None:
        raise _UNAUTHENTICATED
    claims = tokens.read(token, secret=settings.auth.secret_key)
    account = await principals.staff_for(db, claims)
    if account is None:
        raise _UNAUTHENTICATED
    return account


StaffDep = Annotated[StaffAccount, Depends(current_staff)]


def require(*roles: Role) -> Callable[[StaffAccount], Awaitable[StaffAccount]]:
    """A dependency that lets only these roles through (403 otherwise)."""

    async def check(staff: StaffDep) -> StaffAccount:
        if staff.role not in roles:
            allowed = ", ".join(r.value for r in roles)
            raise HTTPException(status.HTTP_403_FORBIDDEN, detail=f"this needs the role {allowed}")
        return staff

    return check


AnyStaffDep = Annotated[
    StaffAccount, Depends(require(Role.INSTRUCTOR, Role.RESEARCHER, Role.ADMIN))
]
InstructorDep = Annotated[StaffAccount, Depends(require(Role.INSTRUCTOR, Role.ADMIN))]
AdminDep = Annotated[StaffAccount, Depends(require(Role.ADMIN))]
