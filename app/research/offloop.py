"""The exports' own thread, event loop and database connections (issue 31).

An export reads a whole study: hundreds of thousands of rows, each decoded, scrubbed of names
and encoded as CSV or JSON. On the event loop that ticks the live sessions, four full downloads
of a 230 MB database let a session send 108 of its 660 states (gaps of 7.9 s); and a streamed
export held a pooled connection for as long as its reader took, so 15 readers that stopped
after the headers emptied the pool the live sessions write with (`/healthz` and sign-in
answered 500, the group writer waited 57-84 s, the watchdog ended the session).

So no export runs on the loop or its pool. A streamed export (CSV or JSON Lines) runs in the
exports' process (app/research/exporter.py), which encodes the rows with a GIL of its own and
hands the loop finished 64 KiB chunks through a Unix socket: a reader that stops reading stops
the export there, not the loop. A file made whole before it is sent (the bundle, a session's
MCAP) is made here, in one thread with an event loop of its own and an engine of its own
(`READERS` connections on PostgreSQL, never the live pool); what that thread computes costs the
live loop a GIL switch interval (1 ms, app/kit/workers.py) at a time.
An in-memory SQLite database has no second connection to the same data: there the exports run
on the main loop and its engine, as before (tests only).
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager
from typing import TypeVar

from sqlalchemy import event, make_url
from sqlalchemy.ext.asyncio import AsyncEngine, AsyncSession, async_sessionmaker

from app.db import create_engine, create_sessionmaker
from app.kit.state import Key
from app.research import exporter

T = TypeVar("T")
READERS = 4  # PostgreSQL connections for exports: as many as run at once (app/research/gates)

Make = Callable[[async_sessionmaker[AsyncSession]], AsyncIterator[str]]


@asynccontextmanager
async def _closing(chunks: AsyncIterator[str]) -> AsyncIterator[AsyncIterator[str]]:
    """`chunks`, closed however the body ends: an export's generator holds a database cursor."""
    try:
        yield chunks
    finally:
        close = getattr(chunks, "aclose", None)
        if close is not None:
            await close()


class ExportLoop:
    """A thread running an event loop, and the engine the exports read with inside it."""

    def __init__(self, url: str) -> None:
        self.url = url
        self._loop = asyncio.new_event_loop()
        self._engine: AsyncEngine | None = None
        self._sessionmaker: async_sessionmaker[AsyncSession] | None = None
        self._thread = threading.Thread(target=self._serve, name="exports", daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        # At the loop's own priority: this thread holds the GIL while it encodes (app/kit/workers)
        self._loop.run_forever()

    def _reading(self) -> async_sessionmaker[AsyncSession]:
        if self._sessionmaker is None:  # made in the export loop: asyncpg binds to its loop
            self._engine = create_engine(self.url, pool_size=READERS)
            self._sessionmaker = create_sessionmaker(self._engine)
        return self._sessionmaker

    async def run(self, work: Callable[[async_sessionmaker[AsyncSession]], Awaitable[T]]) -> T:
        """`work(sessionmaker)` run to its end in the export loop, awaited from this one."""

        async def there() -> T:
            return await work(self._reading())

        return await asyncio.wrap_future(asyncio.run_coroutine_threadsafe(there(), self._loop))

    async def stream(self, make: Make) -> AsyncIterator[bytes]:
        """The encoded chunks of `make(sessionmaker)`, produced in the export process
        (app/research/exporter.py: the rows' encoding holds a GIL of its own, not the loop's),
        joined to at least CHUNK_BYTES; closing this iterator (the reader went, or was too
        slow) stops the export and gives its connection back."""
        async for chunk in exporter.EXPORTER.stream(self.url, make):
            yield chunk

    async def _dispose(self) -> None:
        if self._engine is not None:
            await self._engine.dispose()

    async def close(self) -> None:
        """Dispose of the engine in its loop, then stop the loop and its thread."""
        await asyncio.to_thread(self.close_now)

    def close_now(self) -> None:
        """The same, waited for here (when the app's own engine is disposed: its listener)."""
        if self._loop.is_closed():
            return
        try:
            asyncio.run_coroutine_threadsafe(self._dispose(), self._loop).result(timeout=10)
        finally:
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(10)
            if not self._thread.is_alive():
                self._loop.close()


class OnLoop:
    """The same interface on the main loop and its engine: an in-memory SQLite database."""

    def __init__(self, sessionmaker: async_sessionmaker[AsyncSession]) -> None:
        self._sessionmaker = sessionmaker

    async def run(self, work: Callable[[async_sessionmaker[AsyncSession]], Awaitable[T]]) -> T:
        return await work(self._sessionmaker)

    async def stream(self, make: Make) -> AsyncIterator[str]:
        async with _closing(make(self._sessionmaker)) as chunks:
            async for chunk in chunks:
                yield chunk

    async def close(self) -> None:
        return None


EXPORT_LOOP: Key[ExportLoop | OnLoop] = Key("export_loop")


def export_loop(sessionmaker: async_sessionmaker[AsyncSession]) -> ExportLoop | OnLoop:
    """Where the exports of the sessionmaker's database run (see the module's docstring); an
    export loop ends with that database's engine, however the app ends (a test's included)."""
    database: AsyncEngine = sessionmaker.kw["bind"]
    parsed = make_url(database.url)
    if parsed.get_backend_name() == "sqlite" and parsed.database in (None, "", ":memory:"):
        return OnLoop(sessionmaker)
    made = ExportLoop(database.url.render_as_string(hide_password=False))
    event.listen(database.sync_engine, "engine_disposed", lambda _engine: made.close_now())
    return made
