"""Argon2id password hashing."""

from __future__ import annotations

import functools

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError

_hasher = PasswordHasher()


@functools.cache
def dummy_hash() -> str:
    """Verified against when the email is unknown, so both paths cost one argon2 verification.
    Made at the first unknown email: a process that signs nobody in (the CLI's) never pays."""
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
