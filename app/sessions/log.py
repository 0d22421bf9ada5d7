"""A live session's event log: one transaction per batch of events, published after commit.

Core inserts rather than ORM objects: the 2 Hz loop writes a state event every tick, and the
unit of work would cost more than the tick itself. A live server commits every tick. A headless
run with nobody subscribed may let state-only ticks wait for up to `flush_every` ticks: nothing
is published before it is committed either way, and a commit costs ~2 ms against a simulated
tick's budget of well under one. A held event keeps its own tick's time: batching changes when
it is written, never when it happened (a batch of 120 ticks once stamped its states up to 59 s
ahead of their `elapsed_s`).

Such a run may hold more than state: a batch that would be committed on its own, but that
nobody watches and nobody outside is told of (`telling=False`: no robot command follows it),
is cut as the same batch, with the same seqs, and written with the next one that must be, in
one transaction (issue 32 item 6: 1832 commits for 8 simulated sessions, most of them a quiet
tick's instance, were a fifth of the run's CPU). The same rows go in, in the same order, with
the same ids; `seq` is still the newest committed, and a flush (the session's end, a handover)
writes everything first.

With several processes a log carries its session's lease (`lease`): each batch is written only
if the lease is still this process's at the same epoch, checked in the batch's own transaction
(app/sessions/leases.py). A batch refused so was not written and is told to nobody; the log
then refuses everything (`LeaseLost`), and its process lets go of the session.
"""

from __future__ import annotations

import asyncio
import functools
import json
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime
from typing import Any

from sqlalchemy import func, insert, select, tuple_
from sqlalchemy.engine import Connection
from sqlalchemy.ext.asyncio import AsyncConnection, AsyncEngine

from app.db import group_commit
from app.learning.models import TrainingInstance
from app.learning.rewards import TrainingExample
from app.learning.service import instance_rows
from app.realtime.connection import Encoded
from app.realtime.hub import Hub
from app.sessions import leases
from app.sessions.leases import Lease, LeaseLost
from app.sessions.models import SessionEvent


def channel(session_id: int) -> str:
    return f"session:{session_id}"


def wire(
    *, session_id: int, seq: int, at: datetime, type: str, payload: dict[str, Any]
) -> dict[str, Any]:
    """An event as the websocket pushes it; times aware in UTC (the clock's, or `UTCDateTime`'s
    from storage)."""
    return Encoded(
        type="event",
        seq=seq,
        event={"session_id": session_id, "type": type, "at": at.isoformat(), **payload},
    )


@functools.lru_cache(maxsize=256)
def _quoted(kind: str) -> str:
    """An event type as a JSON string (a few dozen types: each quoted once)."""
    return json.dumps(kind)


def wire_logged(*, session_id: int, seq: int, at: datetime, type: str, payload: str) -> Encoded:
    """`wire`'s message for a logged event whose payload is still the JSON text it was stored
    as (a JSON object): its text is spliced, not decoded and encoded again, so that a replay
    page of 500 costs the loop a fraction of a millisecond and no worker thread (whose GIL turns
    a loop sending 20 replays at once waited for, issue 31's row 5). The text parses to
    `wire`'s message; the dict holds only what a connection reads of it (type and seq)."""
    head = f'"session_id":{session_id},"type":{_quoted(type)},"at":"{at.isoformat()}"'
    inner = payload.strip()[1:-1]  # the object's members, without its braces
    fields = "{" + (head if not inner.strip() else f"{head},{inner}")
    message = Encoded(type="event", seq=seq)
    message._text = f'{{"type":"event","seq":{seq},"event":{fields}}}}}'
    return message


class EventLog:
    def __init__(
        self,
        database: AsyncEngine,
        hub: Hub,
        session_id: int,
        *,
        seq: int,
        flush_every: int = 1,
        lease: Lease | None = None,
    ) -> None:
        self.database = database
        self.hub = hub
        self.session_id = session_id
        self.seq = seq
        self.flush_every = flush_every
        self.lease = lease  # several processes: this process's lease on the session
        self.lost = False  # a write was refused: another process runs the session now
        self._held: list[tuple[str, dict[str, Any], Sequence[TrainingExample]]] = []
        self._held_at: list[datetime] = []  # each held event's own time
        self._held_ticks = 0
        self._cut: list[EventWrite] = []  # batches cut but not yet written, in order
        self._cut_events = 0  # their events: the next batch's seqs come after them
        self._unwritten_ticks = 0  # commits since the last write
        # A write still going on whose caller was cancelled (or that failed), with its batches
        self._pending: tuple[asyncio.Future[list[Any]], list[EventWrite]] | None = None

    async def commit(
        self,
        events: Sequence[tuple[str, dict[str, Any], Sequence[TrainingExample]]],
        *,
        at: datetime,
        feature_schema_version: int,
        telling: bool = True,
    ) -> None:
        """Log the events (and the training instances each gave), then publish them.
        `telling=False`: the caller tells nobody of them when this returns (see the module's
        doc); by default it does, and they are committed first. `LeaseLost`: another process
        took the session over, and nothing of this batch is written."""
        await self._settle()  # before anything is numbered
        if self.lost:
            raise LeaseLost(self.session_id)
        self._held.extend(events)
        self._held_at.extend(at for _ in events)
        self._held_ticks += 1
        self._unwritten_ticks += 1
        only_state = all(kind == "state" for kind, _, _ in events)
        watched = self.hub.subscriber_count(channel(self.session_id)) > 0
        if only_state and not watched and self._held_ticks < self.flush_every:
            return
        if watched or telling or self._unwritten_ticks >= self.flush_every:
            await self.flush(at=at, feature_schema_version=feature_schema_version)
        else:
            self._cut_held(at=at, feature_schema_version=feature_schema_version)

    async def resync(self) -> None:
        """Carry on after the newest seq in storage: a commit whose caller was cancelled (a stuck
        loop the watchdog ended) may still have landed. Ordered after every queued commit."""

        async def newest(connection: AsyncConnection) -> int | None:
            found: int | None = await connection.scalar(
                select(func.max(SessionEvent.seq)).where(SessionEvent.session_id == self.session_id)
            )
            return found

        await self._write()
        self.seq = max(self.seq, await group_commit(self.database).run(newest) or 0)

    def _cut_held(self, *, at: datetime, feature_schema_version: int) -> None:
        """Everything held becomes one batch, numbered after those cut before it."""
        if self.lost:
            raise LeaseLost(self.session_id)
        events, times = self._held, self._held_at
        self._held, self._held_at, self._held_ticks = [], [], 0
        if not events:
            return
        self._cut.append(
            EventWrite(
                session_id=self.session_id,
                first=self.seq + self._cut_events + 1,
                at=at,
                events=tuple(events),
                feature_schema_version=feature_schema_version,
                times=tuple(times),
                lease=self.lease,
            )
        )
        self._cut_events += len(events)

    async def _write(self) -> None:
        """Commit the batches cut (in the database's shared group commit: together, in one
        transaction where it can), then publish their events in seq order."""
        await self._settle()
        if self.lost:
            raise LeaseLost(self.session_id)
        writes, self._cut, self._unwritten_ticks = self._cut, [], 0
        if not writes:
            return
        pending = asyncio.ensure_future(group_commit(self.database).run_many(writes))
        self._pending = (pending, writes)
        # Shielded: a caller cancelled here (the watchdog ending a stuck loop) leaves the write
        # going on, and whoever writes next settles it first (`_settle`).
        answers = await asyncio.shield(pending)
        self._pending = None
        self._written(writes, answers)

    async def _settle(self) -> None:
        """Account for a write whose caller was cancelled or failed, before anything else is
        numbered: a write that landed is counted and published (its events were committed), one
        that did not gives its seqs back. Without this a watchdog restart skipped the cancelled
        batch's seqs (a gap every tablet read as lost events) or, once counted, wrote them twice
        (`UniqueViolation` on (session_id, seq))."""
        if self._pending is None:
            return
        pending, writes = self._pending
        try:
            # Shielded and kept until settled: a restarted loop stuck again here and cancelled
            # (the writer still stalled) must neither cancel the write nor forget it. Forgotten,
            # its seqs stayed counted and every later batch skipped as many (the two-process
            # bench under load: 21 events lost in 3 sessions).
            answers = await asyncio.shield(pending)
        except Exception:
            self._pending = None
            self._cut_events -= sum(len(w.events) for w in writes)
            return
        self._pending = None
        self._written(writes, answers)

    def _written(
        self, writes: list[EventWrite], answers: list[list[dict[str, Any]] | None]
    ) -> None:
        self._cut_events -= sum(len(w.events) for w in writes)
        if any(rows is None for rows in answers):  # refused: the lease is another's now
            self.lost = True
            self._held, self._held_at, self._cut, self._cut_events = [], [], [], 0
            raise LeaseLost(self.session_id)
        self.seq = max(self.seq, writes[-1].first + len(writes[-1].events) - 1)
        for rows in answers:
            for row in rows or ():
                self.hub.publish(channel(self.session_id), wire(**row))

    async def flush(self, *, at: datetime, feature_schema_version: int) -> None:
        """Commit everything held, then publish it; each event at the time it was committed
        with (`at` is the batch's)."""
        await self._settle()
        self._cut_held(at=at, feature_schema_version=feature_schema_version)
        await self._write()


@dataclass(frozen=True)
class EventWrite:
    """One session's batch of events (and the training instances they gave), as the group
    commit runs it: with its neighbours' batches, one insert per table for the whole group."""

    session_id: int
    first: int  # the seq of the first event
    at: datetime
    events: tuple[tuple[str, dict[str, Any], Sequence[TrainingExample]], ...]
    feature_schema_version: int
    times: tuple[datetime, ...] | None = None  # each event's own time; else all at `at`
    lease: Lease | None = None  # written only while this is still the session's lease

    def time(self, index: int) -> datetime:
        return self.at if self.times is None else self.times[index]

    def rows(self) -> list[tuple[dict[str, Any], Sequence[TrainingExample]]]:
        """The events as `session_event` rows with their examples: those that taught first,
        then the rest, in seq order within each (the order of the ids, as before merging)."""
        made = [
            (
                {
                    "session_id": self.session_id,
                    "seq": self.first + index,
                    "at": self.time(index),
                    "type": kind,
                    "payload": payload,
                },
                examples,
            )
            for index, (kind, payload, examples) in enumerate(self.events)
        ]
        return [m for m in made if m[1]] + [m for m in made if not m[1]]

    async def __call__(self, connection: AsyncConnection) -> list[dict[str, Any]] | None:
        return (await self.run_merged(connection, [self]))[0]

    @classmethod
    async def run_merged(
        cls, connection: AsyncConnection, pieces: Sequence[EventWrite]
    ) -> list[list[dict[str, Any]] | None]:
        """`write_merged` on an async connection (the group commit's thread writer, on SQLite
        files, calls it on its own connection in one trip)."""
        return await connection.run_sync(cls.write_merged, pieces)

    @classmethod
    def write_merged(
        cls, connection: Connection, pieces: Sequence[EventWrite]
    ) -> list[list[dict[str, Any]] | None]:
        """Every piece's events in one insert and every instance in another; each piece
        answers with its rows in seq order, or None if its lease was taken over (unwritten)."""
        held = {p.session_id: p.lease for p in pieces if p.lease is not None}
        refused: set[int] = set()
        if held:  # the leases stay theirs until this transaction ends
            fence = leases.fence(held, dialect=connection.dialect.name)
            refused = set(held) - set(connection.execute(fence).scalars())
        written = [p for p in pieces if p.session_id not in refused]
        answers = cls._insert(connection, written) if written else []
        by_piece = dict(zip(map(id, written), answers, strict=True))
        return [by_piece.get(id(p)) for p in pieces]

    @classmethod
    def _insert(
        cls, connection: Connection, pieces: Sequence[EventWrite]
    ) -> list[list[dict[str, Any]]]:
        made = [(piece, piece.rows()) for piece in pieces]
        rows = [row for _, piece_rows in made for row, _ in piece_rows]
        # One executemany; the ids of the events that taught are read back by (session, seq).
        # (Not INSERT ... RETURNING: ordered RETURNING makes SQLite insert row by row.)
        connection.execute(insert(SessionEvent), rows)
        taught = [
            (piece, row, examples)
            for piece, piece_rows in made
            for row, examples in piece_rows
            if examples
        ]
        ids: dict[tuple[int, int], int] = {}
        if taught:
            keys = [(row["session_id"], row["seq"]) for _, row, _ in taught]
            found = connection.execute(
                select(SessionEvent.session_id, SessionEvent.seq, SessionEvent.id).where(
                    tuple_(SessionEvent.session_id, SessionEvent.seq).in_(keys)
                )
            )
            ids = {(sid, seq): event_id for sid, seq, event_id in found}
        instances: list[dict[str, Any]] = []
        for piece, row, examples in taught:
            instances += instance_rows(
                examples,
                feature_schema_version=piece.feature_schema_version,
                session_id=piece.session_id,
                event_id=ids[(row["session_id"], row["seq"])],
                at=row["at"],
            )
        if instances:
            connection.execute(insert(TrainingInstance), instances)
        return [
            sorted((r for r, _ in piece_rows), key=lambda r: r["seq"]) for _, piece_rows in made
        ]
