"""Staff accounts: create and authenticate."""

from __future__ import annotations

import re
import unicodedata

from sqlalchemy import func, select
from sqlalchemy.ext.asyncio import AsyncSession

from app.auth.models import Role, StaffAccount, new_token_key
from app.auth.passwords import hash_password, verify_password

_EMAIL = re.compile(r"^[^@\s]+@[^@\s]+$")
MIN_PASSWORD_LENGTH = 8


def normalise_email(email: str) -> str:
    """The one form of an email that sign-in, its limiter and new accounts all use: NFKC (so
    full-width or compatibility characters are the plain ones), no surrounding space, lower case."""
    return unicodedata.normalize("NFKC", email).strip().lower()


class StaffError(ValueError):
    """A staff account cannot be created as asked."""


async def create_staff(
    session: AsyncSession, *, email: str, password: str, role: Role
) -> StaffAccount:
    """A new staff account; refuses a malformed email, a short password or a taken email."""
    email = normalise_email(email)
    if not _EMAIL.match(email):
        raise StaffError(f"not an email address: {email!r}")
    if len(password) < MIN_PASSWORD_LENGTH:
        raise StaffError(f"the password must have at least {MIN_PASSWORD_LENGTH} characters")
    if await get_by_email(session, email=email) is not None:
        raise StaffError(f"a staff account for {email} already exists")
    account = StaffAccount(email=email, password_hash=hash_password(password), role=role.value)
    session.add(account)
    await session.flush()
    return account


async def get_by_email(session: AsyncSession, *, email: str) -> StaffAccount | None:
    """The account with this email (case-insensitive), or None."""
    return await session.scalar(
        select(StaffAccount).where(func.lower(StaffAccount.email) == normalise_email(email))
    )


async def authenticate(session: AsyncSession, *, email: str, password: str) -> StaffAccount | None:
    """The account if the password matches, else None (same cost either way)."""
    account = await get_by_email(session, email=email)
    ok = verify_password(account.password_hash if account else None, password)
    return account if ok else None


async def remove_staff(session: AsyncSession, *, email: str) -> StaffAccount:
    """Delete the account; its tokens end with it (and open sockets close, app/auth/principals)."""
    account = await get_by_email(session, email=email)
    if account is None:
        raise StaffError(f"no staff account for {normalise_email(email)}")
    await session.delete(account)
    await session.flush()
    return account


async def set_role(session: AsyncSession, *, email: str, role: Role) -> StaffAccount:
    """Give the account another role; its tokens end (they carry the old one): sign in again."""
    account = await get_by_email(session, email=email)
    if account is None:
        raise StaffError(f"no staff account for {normalise_email(email)}")
    account.role, account.token_key = role.value, new_token_key()
    await session.flush()
    return account
