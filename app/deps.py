"""Request dependencies shared by every package: settings and a transactional DB session."""

from __future__ import annotations

from collections.abc import AsyncIterator
from typing import Annotated

from fastapi import Depends, Request
from sqlalchemy.ext.asyncio import AsyncSession

from app.db import transaction
from app.settings import Settings


def get_settings(request: Request) -> Settings:
    """The settings the app was built with."""
    settings: Settings = request.app.state.settings
    return settings


async def get_db(request: Request) -> AsyncIterator[AsyncSession]:
    """A session whose transaction commits when the handler returns and rolls back if it raises."""
    async with transaction(request.app.state.sessionmaker) as session:
        yield session


SettingsDep = Annotated[Settings, Depends(get_settings)]
# scope="function": the transaction commits before the response is sent, so a client that
# hears 201 can read what it wrote (on the default scope FastAPI commits after sending).
DbDep = Annotated[AsyncSession, Depends(get_db, scope="function")]
