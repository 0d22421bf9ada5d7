"""Argon2id password hashing."""

from __future__ import annotations

import functools

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError

_hasher = PasswordHasher()


@functools.cache
def dummy_hash() -> str:
    """Verified against when the email is unknown, so both paths cost one argon2 verification.
    Made once, when the sign-in endpoints are imported (`app.auth.endpoints`), or at the first
    unknown email: a command that signs nobody in (`insitu simulate`, which seeds through
    `app.auth.service`) never pays its argon2 hash (~0.2-0.7 s of a core)."""
    return _hasher.hash("insitu-no-such-account")


def hash_password(password: str) -> str:
    """An argon2id hash of `password`, salted."""
    return _hasher.hash(password)


def verify_password(password_hash: str | None, password: str) -> bool:
    """Whether `password` matches; with no hash, spend the same time and say no."""
    try:
        _hasher.verify(password_hash or dummy_hash(), password)
    except (VerificationError, InvalidHashError):
        return False
    return password_hash is not None
