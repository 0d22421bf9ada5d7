"""How the exports write a time: as they always have, so that one run exports the same bytes.

The database hands every time back in UTC, timezone-aware (`UTCDateTime`, app/db.py). The exports
(CSV and JSON lines, bundles, MCAP recordings, the figures' points) were written before that:
from PostgreSQL with the offset (`2026-01-05T09:00:00+00:00`), from SQLite without one
(`2026-01-05T09:00:00`, in UTC all the same). They keep that (issue 19: what a researcher's
files and scripts saw, they still see), here, and nowhere else.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy.ext.asyncio import AsyncSession


def with_offset(db: AsyncSession) -> bool:
    """Whether this database's exports write a time with its offset (PostgreSQL's do)."""
    return db.get_bind().dialect.name != "sqlite"


def as_written(value: Any, *, offset: bool) -> Any:
    """`value` as the exports write it: a time without its UTC offset unless `offset`."""
    if isinstance(value, datetime) and not offset:
        return value.replace(tzinfo=None)
    return value
