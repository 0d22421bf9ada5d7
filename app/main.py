"""The FastAPI application."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI
from sqlalchemy import text

from app import __version__
from app.auth.endpoints import router as auth_router
from app.db import create_engine, create_sessionmaker
from app.deps import DbDep
from app.participants.endpoints import router as participants_router
from app.programme.endpoints import router as programme_router
from app.settings import Settings, get_settings


def create_app(settings: Settings | None = None) -> FastAPI:
    """The app with its engine; the engine is disposed of when the app shuts down."""
    settings = settings or get_settings()
    engine = create_engine(settings.database_url)

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        yield
        await engine.dispose()

    app = FastAPI(title="insitu", version=__version__, lifespan=lifespan)
    app.state.settings = settings
    app.state.engine = engine
    app.state.sessionmaker = create_sessionmaker(engine)

    @app.get("/healthz", tags=["health"])
    async def healthz(db: DbDep) -> dict[str, str]:
        await db.execute(text("SELECT 1"))
        return {"status": "ok", "database": engine.dialect.name, "version": __version__}

    app.include_router(auth_router)
    app.include_router(programme_router)
    app.include_router(participants_router)
    return app
