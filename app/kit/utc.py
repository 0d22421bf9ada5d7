"""Times the API sends are always in UTC with their offset, whatever the database gave back.

SQLite keeps no time zone: a `DateTime(timezone=True)` column written as UTC is read back naive,
and "2026-01-05T09:00:00" is not an RFC 3339 date-time, which the OpenAPI schema promises (the
schemathesis suite in tests/test_fuzz.py checks every documented answer against it).
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Annotated

from pydantic import AfterValidator


def as_utc(at: datetime) -> datetime:
    """`at` with its offset; a naive time is UTC, as every column here is written."""
    return at.replace(tzinfo=UTC) if at.tzinfo is None else at


UtcDateTime = Annotated[datetime, AfterValidator(as_utc)]
