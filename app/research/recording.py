"""One session's log as an MCAP recording (https://mcap.dev), which Foxglove opens.

Every logged event becomes one message, on the channel of its kind, at the time the log gives
it (`log_time` and `publish_time`, ns since 1970 UTC) and with its `seq` as the MCAP sequence;
messages are JSON with a JSON Schema per channel (app/research/channels.py: every field named
and typed, the ones always written required; `/state`'s features by name). `/readings` is
derived, not logged: the sensor values each `state` event carried, so a plot of heart rate
needs no digging in `/state`. Names are scrubbed by the export's own function, as in every
other export.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import IO, Any

from mcap.writer import Writer
from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app import __version__
from app.participants.models import Participant
from app.research import channels, scrub
from app.research.channels import OTHERS, READING_FIELDS, READINGS, TOPICS
from app.research.export import BATCH
from app.sessions.models import Session, SessionEvent


@dataclass
class Recording:
    """What was written: messages per channel, in the order of the log."""

    session_id: int
    messages: dict[str, int] = field(default_factory=dict)

    @property
    def events(self) -> int:
        return sum(n for topic, n in self.messages.items() if topic != READINGS)


def _utc(at: datetime) -> datetime:
    return at.replace(tzinfo=UTC) if at.tzinfo is None else at.astimezone(UTC)


def _ns(at: datetime) -> int:
    """Nanoseconds since 1970 UTC, exactly (a float timestamp would round the microseconds)."""
    whole = at - datetime(1970, 1, 1, tzinfo=UTC)
    return (whole.days * 86_400 + whole.seconds) * 1_000_000_000 + whole.microseconds * 1_000


class RecordingWriter:
    """Writes events, in log order, as one MCAP file; channels are registered as they appear."""

    def __init__(
        self,
        output: IO[bytes],
        *,
        session_id: int,
        names: scrub.Names,
        participant_id: int,
        metadata: dict[str, str],
    ) -> None:
        self.writer = Writer(output)
        self.writer.start(profile="", library=f"insitu {__version__}")
        self.writer.add_metadata("insitu.session", metadata)
        self.names = names  # every name each participant has had (app/research/scrub.py)
        self.participant_id = participant_id
        self.channels: dict[str, int] = {}
        self.recording = Recording(session_id)

    def add(self, seq: int, at: datetime, kind: str, payload: dict[str, Any]) -> None:
        body = scrub.scrub(kind, payload, self.names, self.participant_id)
        at = _utc(at)  # SQLite's are naive UTC
        message = {"seq": seq, "type": kind, "at": at.isoformat(), **body}
        if kind == "state":  # by name, so that Foxglove plots /state.features.heart_rate
            message["features"] = channels.named(body.get("features"))
        time = _ns(at)
        self._add(TOPICS.get(kind, OTHERS), time, seq, message)
        if kind == "state":
            readings = {"seq": seq, "type": kind, "at": message["at"]}
            readings |= {name: body.get(name) for name in READING_FIELDS}
            self._add(READINGS, time, seq, readings)

    def add_all(self, events: Sequence[Any]) -> None:
        """(seq, at, type, payload) rows, as the database gives them."""
        for seq, at, kind, payload in events:
            self.add(seq, at, kind, payload)

    def finish(self) -> Recording:
        # mcap 1.6 leaves finish() unannotated
        self.writer.finish()  # type: ignore[no-untyped-call]
        return self.recording

    def _add(self, topic: str, time: int, seq: int, message: dict[str, Any]) -> None:
        data = json.dumps(message, separators=(",", ":")).encode()
        channel = self._channel(topic)
        self.writer.add_message(channel, log_time=time, data=data, publish_time=time, sequence=seq)
        self.recording.messages[topic] = self.recording.messages.get(topic, 0) + 1

    def _channel(self, topic: str) -> int:
        if topic not in self.channels:
            schema = self.writer.register_schema(
                name=channels.TITLES[topic], encoding="jsonschema", data=channels.encoded(topic)
            )
            self.channels[topic] = self.writer.register_channel(
                topic=topic, message_encoding="json", schema_id=schema
            )
        return self.channels[topic]


async def write_session(
    sessionmaker: async_sessionmaker[AsyncSession], session_id: int, output: IO[bytes]
) -> Recording | None:
    """One session's log as MCAP into `output`, a batch of events at a time; None if there is
    no such session."""
    async with sessionmaker() as db:
        found = (
            await db.execute(
                select(Session, Participant.code)
                .join(Participant, Participant.id == Session.participant_id)
                .where(Session.id == session_id)
            )
        ).one_or_none()
        if found is None:
            return None
        session, code = found
        names = await scrub.names_of(db)
        metadata = {
            "session_id": str(session.id),
            "participant_code": code,
            "scenario": session.scenario,
            "condition": session.condition,
            "status": session.status,
            # with its offset whatever the database (SQLite gives naive UTC)
            "started_at": ""
            if session.started_at is None
            else _utc(session.started_at).isoformat(),
        }
        writer = RecordingWriter(
            output,
            session_id=session_id,
            names=names,
            participant_id=session.participant_id,
            metadata=metadata,
        )
        result = await db.stream(
            select(SessionEvent.seq, SessionEvent.at, SessionEvent.type, SessionEvent.payload)
            .where(SessionEvent.session_id == session_id)
            .order_by(SessionEvent.seq)
            .execution_options(yield_per=BATCH)
        )
        # Encoding is the cost (about 0.7 ms an event, mostly JSON): each batch is written in a
        # worker thread, so live sessions' 2 Hz loops keep ticking while a recording is made.
        async for batch in result.partitions(BATCH):
            await asyncio.to_thread(writer.add_all, batch)
    return await asyncio.to_thread(writer.finish)
