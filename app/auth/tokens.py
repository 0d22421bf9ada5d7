"""Signed, expiring bearer tokens (HS256 JWT) for staff."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime, timedelta

import jwt

ALGORITHM = "HS256"


@dataclass(frozen=True, slots=True)
class TokenClaims:
    staff_id: int
    role: str
    key: str  # the account's token key when it was issued
    expires_at: float  # epoch seconds


def issue(*, staff_id: int, role: str, key: str, secret: str, minutes: int) -> str:
    """A token for the staff account that expires after `minutes`."""
    now = datetime.now(UTC)
    claims = {
        "sub": str(staff_id),
        "role": role,
        "key": key,
        "iat": now,
        "exp": now + timedelta(minutes=minutes),
    }
    return jwt.encode(claims, secret, algorithm=ALGORITHM)


def read(token: str, *, secret: str) -> TokenClaims | None:
    """The claims of a valid, unexpired token, or None."""
    try:
        claims = jwt.decode(
            token, secret, algorithms=[ALGORITHM], options={"require": ["exp", "sub", "key"]}
        )
        return TokenClaims(
            staff_id=int(claims["sub"]),
            role=str(claims["role"]),
            key=str(claims["key"]),
            expires_at=float(claims["exp"]),
        )
    except (jwt.PyJWTError, KeyError, ValueError):
        return None
