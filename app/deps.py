"""Request dependencies shared by every package: the app's typed state, settings, the database
and a transactional DB session; and the keys of the shared objects of the floors below."""

from __future__ import annotations

from collections.abc import AsyncIterator, Awaitable, Callable
from typing import Annotated, TypeVar

from fastapi import Depends, Request
from sqlalchemy.ext.asyncio import AsyncEngine, AsyncSession, async_sessionmaker

from app.db import transaction
from app.kit.clock import Clock
from app.kit.state import AppState, Key
from app.settings import Settings

T = TypeVar("T")

SETTINGS: Key[Settings] = Key("settings")
DATABASE: Key[AsyncEngine] = Key("database")
SESSIONMAKER: Key[async_sessionmaker[AsyncSession]] = Key("sessionmaker")
# The engine's clock (real live, simulated in tests), set when the engine starts.
CLOCK: Key[Clock] = Key("clock")


# Every dependency here is `async def`, though none awaits: FastAPI runs a plain `def` dependency
# in its thread pool, one hop there and back per dependency per request, each taking the GIL
# from the live loop's thread (3 hops per sign-in; 100 sign-ins at once held the loop 0.5 s).
async def get_state(request: Request) -> AppState:
    """The app's shared objects."""
    return AppState(request.app)


StateDep = Annotated[AppState, Depends(get_state)]


def reads(key: Key[T]) -> Callable[[Request], Awaitable[T]]:
    """A dependency that reads one shared object: `Annotated[Hub, Depends(reads(HUB))]`."""

    async def read(request: Request) -> T:
        return AppState(request.app)[key]

    read.__name__ = f"read_{key.name}"
    return read


async def get_settings(request: Request) -> Settings:
    """The settings the app was built with."""
    return AppState(request.app)[SETTINGS]


async def get_db(request: Request) -> AsyncIterator[AsyncSession]:
    """A session whose transaction commits when the handler returns and rolls back if it raises."""
    async with transaction(AppState(request.app)[SESSIONMAKER]) as session:
        yield session


SettingsDep = Annotated[Settings, Depends(get_settings)]
DatabaseDep = Annotated[AsyncEngine, Depends(reads(DATABASE))]
SessionmakerDep = Annotated[async_sessionmaker[AsyncSession], Depends(reads(SESSIONMAKER))]
# scope="function": the transaction commits before the response is sent, so a client that
# hears 201 can read what it wrote (on the default scope FastAPI commits after sending).
DbDep = Annotated[AsyncSession, Depends(get_db, scope="function")]
