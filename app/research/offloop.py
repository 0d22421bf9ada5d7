"""The exports' own thread, event loop and database connections (issue 31).

An export reads a whole study: hundreds of thousands of rows, each decoded, scrubbed of names
and encoded as CSV or JSON. On the event loop that ticks the live sessions, four full downloads
of a 230 MB database let a session send 108 of its 660 states (gaps of 7.9 s); and a streamed
export held a pooled connection for as long as its reader took, so 15 readers that stopped
after the headers emptied the pool the live sessions write with (`/healthz` and sign-in
answered 500, the group writer waited 57-84 s, the watchdog ended the session).

So every export runs here: one thread with an event loop of its own and an engine of its own
(`READERS` connections on PostgreSQL, never the live pool). The request's handler on the main
loop only passes chunks of at least `CHUNK_BYTES` on to the client through a queue of
`QUEUED_CHUNKS`, so a reader that stops reading stops the export, not the loop; what the
export thread computes costs the live loop at most a GIL switch interval (5 ms) at a time.
An in-memory SQLite database has no second connection to the same data: there the exports run
on the main loop and its engine, as before (tests only).
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager
from typing import Any, TypeVar

from sqlalchemy import event, make_url
from sqlalchemy.ext.asyncio import AsyncEngine, AsyncSession, async_sessionmaker

from app.db import create_engine, create_sessionmaker
from app.kit.state import Key

T = TypeVar("T")
READERS = 4  # PostgreSQL connections for exports: as many as run at once (app/research/gates)
CHUNK_BYTES = 64 * 1024  # what crosses between the loops at a time (a JSON line is ~300 bytes)
QUEUED_CHUNKS = 4  # per export, waiting for its reader: 256 KiB of memory at most
_DONE = object()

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

    async def stream(self, make: Make) -> AsyncIterator[str]:
        """The chunks of `make(sessionmaker)`, produced in the export loop, joined to at least
        CHUNK_BYTES; closing this iterator (the reader went, or was too slow) stops the export
        and gives its connection back."""
        here = asyncio.get_running_loop()
        queue: asyncio.Queue[Any] = asyncio.Queue(QUEUED_CHUNKS)

        async def hand(item: Any) -> None:  # waits, in the export loop, for room in the queue
            await asyncio.wrap_future(asyncio.run_coroutine_threadsafe(queue.put(item), here))

        async def produce() -> None:
            try:
                pending: list[str] = []
                size = 0
                async with _closing(make(self._reading())) as chunks:
                    async for chunk in chunks:
                        pending.append(chunk)
                        size += len(chunk)
                        if size >= CHUNK_BYTES:
                            await hand("".join(pending))
                            pending, size = [], 0
                if pending:
                    await hand("".join(pending))
                await hand(_DONE)
            except asyncio.CancelledError:
                raise
            except BaseException as error:  # the reader learns of it (its stream breaks)
                await hand(error)

        producing = asyncio.run_coroutine_threadsafe(produce(), self._loop)
        try:
            while True:
                item = await queue.get()
                if item is _DONE:
                    return
                if isinstance(item, BaseException):
                    raise item
                yield item
        finally:
            producing.cancel()  # a no-op once it has finished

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
