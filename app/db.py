"""The database: declarative base, async engine with SQLite pragmas, and session factory."""

from __future__ import annotations

import asyncio
import logging
import sqlite3
import time
import weakref
from collections.abc import AsyncIterator, Awaitable, Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import asynccontextmanager
from datetime import UTC, datetime
from functools import partial
from pathlib import Path
from typing import Any

from sqlalchemy import DateTime, Dialect, MetaData, TypeDecorator, event
from sqlalchemy import create_engine as create_sync_engine
from sqlalchemy.engine import URL, make_url
from sqlalchemy.ext.asyncio import (
    AsyncConnection,
    AsyncEngine,
    AsyncSession,
    async_sessionmaker,
    create_async_engine,
)
from sqlalchemy.orm import DeclarativeBase
from sqlalchemy.pool import StaticPool

from app.kit import jsontext

# Named constraints so that Alembic can alter them on SQLite and PostgreSQL alike.
NAMING_CONVENTION = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


class Base(DeclarativeBase):
    metadata = MetaData(naming_convention=NAMING_CONVENTION)


def utcnow() -> datetime:
    """The current time, timezone-aware in UTC."""
    return datetime.now(UTC)


class UTCDateTime(TypeDecorator[datetime]):
    """A time stored in UTC and read back timezone-aware in UTC, from SQLite (which keeps no
    zone and hands back naive times) as from PostgreSQL. A naive time given to it is UTC, as
    every time here is written; the schema's type is `DateTime(timezone=True)`, unchanged."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        if value is None:
            return None
        return value.replace(tzinfo=UTC) if value.tzinfo is None else value.astimezone(UTC)

    def process_result_value(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        if value is None:
            return None
        return value.replace(tzinfo=UTC) if value.tzinfo is None else value.astimezone(UTC)


def _sqlite_pragmas(dbapi_connection: Any, _record: Any, *, durable: bool = True) -> None:
    cursor = dbapi_connection.cursor()
    # WAL lets the 2 Hz loop write while the tablet and exports read; FULL makes every commit
    # survive a power cut (the event log is the source of truth). NORMAL (a file rebuilt by
    # each run, `insitu simulate`'s): a power cut may lose the newest commits, never corrupts
    # the file, and a commit waits for no fsync (issue 32 item 6: half a headless run's time
    # went waiting on them, 1832 for 8 sessions).
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute(f"PRAGMA synchronous={'FULL' if durable else 'NORMAL'}")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.execute("PRAGMA busy_timeout=5000")
    cursor.close()


def _rollback_if_open(rollback: Callable[[Any], None], dbapi_connection: Any) -> None:
    """SQLite: roll back only a transaction that is open. The driver begins one only before a
    write, so a session that only read ends with nothing to roll back, and through aiosqlite
    that nothing was a trip to its thread and back for every read session (issue 35: 7 % of
    the loop's samples at 100 sessions, session starts and subscriptions). The flag is read
    between statements: the connection is back from its one user, no statement in flight."""
    driver = getattr(dbapi_connection, "_connection", None)  # aiosqlite's, around sqlite3's
    inner = getattr(driver, "_connection", None)
    if isinstance(inner, sqlite3.Connection) and not inner.in_transaction:
        return
    rollback(dbapi_connection)


# Engines made with durable=False (a weak map: an engine is not ours to add attributes to).
_NOT_DURABLE: weakref.WeakSet[AsyncEngine] = weakref.WeakSet()


def create_engine(url: str, *, pool_size: int | None = None, durable: bool = True) -> AsyncEngine:
    """An async engine for `url`; SQLite gets WAL and foreign keys, and its folder is created.

    `hide_parameters`: a failed statement's error (and so its logged traceback) names no bound
    values, which hold participants' names and personality traits. `pool_size`: at most that
    many connections, none beyond (the exports' engine, app/research/offloop.py). `durable`:
    False for a file nobody keeps (a headless simulation's): commits are not flushed to the
    disk one by one, and the group commit writes on the loop's own thread (nobody waits for a
    headless run's loop; two thread hops a commit, each waiting for a core on a loaded
    machine, were a third of its wall time); what is written, and its order, is the same."""
    parsed = make_url(url)
    bounded: dict[str, Any] = {}
    if pool_size is not None:
        bounded = {"pool_size": pool_size, "max_overflow": 0}
    if parsed.get_backend_name() == "sqlite":
        if parsed.database and parsed.database != ":memory:":
            Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
        engine = create_async_engine(
            url, hide_parameters=True, json_serializer=jsontext.dumps, **bounded
        )
        event.listen(engine.sync_engine, "connect", partial(_sqlite_pragmas, durable=durable))
        dialect = engine.sync_engine.dialect
        dialect.do_rollback = partial(_rollback_if_open, dialect.do_rollback)  # type: ignore[method-assign]
        if not durable:
            _NOT_DURABLE.add(engine)
        return engine
    return create_async_engine(
        url, pool_pre_ping=True, hide_parameters=True, json_serializer=jsontext.dumps, **bounded
    )


def create_sessionmaker(engine: AsyncEngine) -> async_sessionmaker[AsyncSession]:
    """Sessions that keep loaded objects usable after commit."""
    return async_sessionmaker(engine, expire_on_commit=False)


@asynccontextmanager
async def transaction(
    sessionmaker: async_sessionmaker[AsyncSession],
) -> AsyncIterator[AsyncSession]:
    """One session in one transaction: committed if the body returns, rolled back if it raises."""
    async with sessionmaker() as session, session.begin():
        yield session


Work = Callable[[AsyncConnection], Awaitable[Any]]
log = logging.getLogger("insitu.db")


class ThreadWriter:
    """SQLite files: a group of mergeable pieces written in one trip to a thread of its own, on
    a plain sqlite3 connection with the same pragmas, where aiosqlite makes three or four trips
    to its thread per statement (cursor, execute, fetch, close) and one more to commit, each
    waiting its turn on the busy loop (issue 24). The pieces' class gives `write_merged`."""

    def __init__(self, url: URL, *, durable: bool = True) -> None:
        # One connection, used and closed in the thread only (sqlite3 ties it to its thread):
        # the writer's, or (not durable: a headless run's file) the loop's own.
        self.engine = create_sync_engine(
            url.set(drivername="sqlite"),
            hide_parameters=True,
            poolclass=StaticPool,
            json_serializer=jsontext.dumps,
        )
        event.listen(self.engine, "connect", partial(_sqlite_pragmas, durable=durable))
        self.inline = not durable
        self._thread = ThreadPoolExecutor(max_workers=1, thread_name_prefix="group-commit")

    def close(self) -> None:
        """Close the connection (in its thread; waited for): when the async engine is disposed,
        none may outlive its connections, since the last to close checkpoints the WAL into the
        database file (a copy of the file alone would miss the newest events)."""
        if self.inline:
            self.engine.dispose()
            return
        try:
            self._thread.submit(self.engine.dispose).result(timeout=30)
        except RuntimeError:  # the thread is gone (the interpreter is exiting): close here
            self.engine.dispose()

    @staticmethod
    def takes(works: Sequence[Work]) -> bool:
        """Whether the group is all of one kind that writes on a plain connection."""
        kind = type(works[0])
        return hasattr(kind, "write_merged") and all(type(w) is kind for w in works)

    async def run(self, works: Sequence[Work]) -> list[Any]:
        write_merged = type(works[0]).write_merged  # type: ignore[attr-defined]

        def write() -> list[Any]:
            with self.engine.begin() as connection:
                return list(write_merged(connection, works))

        if self.inline:
            return write()
        return await asyncio.get_running_loop().run_in_executor(self._thread, write)


def _thread_writer(database: AsyncEngine) -> ThreadWriter | None:
    url = database.url
    if url.get_backend_name() != "sqlite" or url.database in (None, "", ":memory:"):
        return None
    writer = ThreadWriter(url, durable=database not in _NOT_DURABLE)
    event.listen(database.sync_engine, "engine_disposed", lambda _engine: writer.close())
    return writer


async def _run_all(connection: AsyncConnection, works: Sequence[Work]) -> list[Any]:
    """Each piece in queue order (a read such as relearn's snapshot sees exactly what was
    queued before it). Neighbouring pieces of one class with a `run_merged(connection, pieces)`
    classmethod run as one call of it, which answers each piece in order."""
    results: list[Any] = []
    start = 0
    while start < len(works):
        kind = type(works[start])
        merge = getattr(kind, "run_merged", None)
        end = start + 1
        if merge is None:
            results.append(await works[start](connection))
        else:
            while end < len(works) and type(works[end]) is kind:
                end += 1
            results.extend(await merge(connection, works[start:end]))
        start = end
    return results


class Turns:
    """Whose turn it is to write, in this process, on a database with one write lock (SQLite).

    Without it a second writer waits for the lock in SQLite's busy handler, which polls in
    sleeps of up to 100 ms. The group writer goes first: an `other` transaction starts only
    while no group is being written and waits for the one in progress; between two groups the
    writer lets the next `other` in, so neither side waits for more than one turn of the other.
    """

    def __init__(self, *, taken: bool = True) -> None:
        self.taken = taken  # False: a database that locks rows (PostgreSQL), nobody waits here
        self._others = asyncio.Lock()  # the other writers, one at a time, first come first served
        self._writing = False
        self._other_writing = False
        self._turn_over = asyncio.Event()  # set whenever nobody is writing

    async def _until_free(self) -> None:
        while self._writing or self._other_writing:
            self._turn_over.clear()
            await self._turn_over.wait()

    def _done(self) -> None:
        self._writing = self._other_writing = False
        self._turn_over.set()

    @asynccontextmanager
    async def writer(self) -> AsyncIterator[None]:
        if not self.taken:
            yield
            return
        await self._until_free()
        self._writing = True  # no await since the check: nobody else can have started
        try:
            yield
        finally:
            self._done()
        if self._others.locked():
            await asyncio.sleep(0)  # the next other writer, woken by _done, starts first

    @asynccontextmanager
    async def other(self) -> AsyncIterator[None]:
        if not self.taken:
            yield
            return
        async with self._others:
            await self._until_free()
            self._other_writing = True
            try:
                yield
            finally:
                self._done()


class GroupCommit:
    """One writer per database: the event logs of every live session share its transactions.

    A 2 Hz session commits every tick; a hundred of them committing on their own make two
    hundred fsyncs a second and, on SQLite, queue on its single write lock. Here each piece of
    work waits for the writer, which runs everything queued in one transaction and one fsync,
    then answers each caller: an event is still committed before anyone is told of it. If the
    group fails (one batch breaks a constraint), each piece runs again alone, so one session's
    fault never costs another its events. Work must build its rows afresh when called.
    The writer task ends when the queue is empty and starts again with the next piece.

    Consecutive pieces of one kind that can be merged (`run_merged`) run as one: the event logs'
    rows go in one statement per table, not two or three per session (issue 24: 90 sessions' ticks
    made ~200 round trips to the database in one group, each waiting its turn on the busy loop,
    and the group's commit waited 19 ms at the median and 376 ms at the 99th percentile).
    """

    def __init__(self, database: AsyncEngine) -> None:
        self.database = database
        self._queue: list[tuple[Work, asyncio.Future[Any], float]] = []
        self._task: asyncio.Task[None] | None = None
        self._since: float | None = None  # when the oldest piece not yet answered was queued
        self.turns = Turns(taken=database.dialect.name == "sqlite")
        self._thread = _thread_writer(database)
        self.groups = 0  # transactions committed, for the benchmark's figures
        self.pieces = 0

    def age_s(self) -> float:
        """How long the oldest piece still unanswered has waited (0 when idle), in real time:
        the watchdog's measure of a writer that has stopped writing."""
        if self._since is None:
            return 0.0
        return time.monotonic() - self._since

    async def run(self, work: Work) -> Any:
        return (await self.run_many([work]))[0]

    async def run_many(self, works: Sequence[Work]) -> list[Any]:
        """Queue the pieces together, in order (so they share a group), and answer each."""
        loop = asyncio.get_running_loop()
        futures: list[asyncio.Future[Any]] = []
        queued = time.monotonic()
        for work in works:
            futures.append(loop.create_future())
            self._queue.append((work, futures[-1], queued))
        if self._since is None:
            self._since = queued
        if self._task is None or self._task.done():
            self._task = asyncio.create_task(self._write(), name="group-commit")
        return [await future for future in futures]

    async def _write(self) -> None:
        group: list[tuple[Work, asyncio.Future[Any], float]] = []
        try:
            while self._queue:
                group, self._queue = self._queue, []
                try:
                    results = await self._run_group([work for work, _, _ in group])
                except Exception:
                    for work, future, _ in group:
                        await self._alone(work, future)
                else:
                    self.groups += 1
                    self.pieces += len(group)
                    for (_, future, _), result in zip(group, results, strict=True):
                        if not future.done():
                            future.set_result(result)
                self._since = self._queue[0][2] if self._queue else None
        except BaseException as error:
            # Cancelled (shutdown) or worse: no caller may wait for ever on an answer that will
            # not come; each learns what happened, and the next piece starts a new writer.
            for _, future, _ in group + self._queue:
                if not future.done():
                    future.set_exception(
                        error
                        if isinstance(error, Exception)
                        else ConnectionAbortedError("the database writer stopped")
                    )
            self._queue = []
            self._since = None
            if not isinstance(error, asyncio.CancelledError):
                log.exception("the group-commit writer failed")
            raise

    async def _run_group(self, works: list[Work]) -> list[Any]:
        async with self.turns.writer():
            if self._thread is not None and ThreadWriter.takes(works):
                return await self._thread.run(works)
            async with self.database.begin() as connection:
                return await _run_all(connection, works)

    async def _alone(self, work: Work, future: asyncio.Future[Any]) -> None:
        try:
            async with self.turns.writer(), self.database.begin() as connection:
                result = await work(connection)
        except Exception as error:
            if not future.done():
                future.set_exception(error)
            return
        self.groups += 1
        self.pieces += 1
        if not future.done():
            future.set_result(result)


_WRITERS: weakref.WeakKeyDictionary[AsyncEngine, GroupCommit] = weakref.WeakKeyDictionary()


def group_commit(database: AsyncEngine) -> GroupCommit:
    """The shared writer of this database engine."""
    writer = _WRITERS.get(database)
    if writer is None:
        writer = _WRITERS[database] = GroupCommit(database)
    return writer


@asynccontextmanager
async def writing(sessionmaker: async_sessionmaker[AsyncSession]) -> AsyncIterator[AsyncSession]:
    """A write transaction of its own that takes its turn with the group writer (`Turns`;
    issue 24: a hundred sessions starting or ending in their own transactions kept the group
    writer in SQLite's busy handler for up to a second): committed if the body returns, rolled
    back if it raises. Nothing inside may wait for the group writer (it waits for this)."""
    database = sessionmaker.kw["bind"]
    async with group_commit(database).turns.other(), sessionmaker() as session, session.begin():
        yield session
