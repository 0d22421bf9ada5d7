"""One session's log as an MCAP recording (https://mcap.dev), which Foxglove opens.

Every logged event becomes one message, on the channel of its kind, at the time the log gives
it (`log_time` and `publish_time`, ns since 1970 UTC) and with its `seq` as the MCAP sequence;
messages are JSON with a JSON Schema per channel. `/readings` is derived, not logged: the sensor
values each `state` event carried, so a plot of heart rate needs no digging in `/state`. Names
are scrubbed by the export's own function, as in every other export.
"""

from __future__ import annotations

import asyncio
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import IO, Any

from mcap.writer import Writer
from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app import __version__
from app.participants.models import Participant
from app.research import scrub, stamps
from app.research.export import BATCH
from app.sessions.models import Session, SessionEvent

READINGS = "/readings"
# The event types each channel carries; anything else (session_started, segment_started, the
# tutor's and companion's events) goes on /session, so nothing logged is left out.
TOPICS = {
    "state": "/state",
    "suggestion": "/suggestion",
    "decision": "/decision",
    "action_executed": "/robot",
    "robot_error": "/robot",
    "robot_online": "/robot",
    "subtitle": "/subtitle",
}
OTHERS = "/session"
READING_FIELDS = ("heart_rate_bpm", "speed_kmh", "speed_mph", "sensors")

_EVENT = {
    "seq": {"type": "integer", "minimum": 1, "description": "order in the session's log"},
    "type": {"type": "string", "description": "event type (docs/protocol.md)"},
    "at": {"type": "string", "format": "date-time"},
}
_NUMBER_OR_NULL = {"type": ["number", "null"]}
SCHEMAS: dict[str, dict[str, Any]] = {
    "/state": {
        "title": "insitu.state",
        "description": "the 2 Hz state: Table III's 20 features (null: missing) and readings",
        "properties": {
            "features": {"type": "array", "items": _NUMBER_OR_NULL, "maxItems": 20},
            "heart_rate_bpm": _NUMBER_OR_NULL,
            "speed_kmh": _NUMBER_OR_NULL,
            "elapsed_s": {"type": "number"},
            "mode": {"type": "string"},
        },
    },
    "/suggestion": {
        "title": "insitu.suggestion",
        "description": "an action the learner or the programme proposes",
        "properties": {
            "id": {"type": "string"},
            "action_type": {"type": "string"},
            "style": {"type": "string"},
            "why": {},
        },
    },
    "/decision": {
        "title": "insitu.decision",
        "description": "what became of a suggestion, with Algorithm 1's reward",
        "properties": {
            "outcome": {"type": "string"},
            "reward": _NUMBER_OR_NULL,
            "action_type": {"type": "string"},
            "style": {"type": "string"},
        },
    },
    "/robot": {
        "title": "insitu.robot",
        "description": "robot commands (action_executed), their failures and recovery",
        "properties": {"commands": {"type": "array"}, "message": {"type": "string"}},
    },
    "/subtitle": {
        "title": "insitu.subtitle",
        "description": "what the robot said, as the kiosk showed it",
        "properties": {"text": {"type": "string"}, "style": {"type": "string"}},
    },
    "/session": {
        "title": "insitu.event",
        "description": "every other logged event: start, segments, PRE, mode, end",
        "properties": {},
    },
    READINGS: {
        "title": "insitu.readings",
        "description": "derived: the sensor values of each state event (not a logged event)",
        "properties": {
            **{name: _NUMBER_OR_NULL for name in READING_FIELDS[:3]},
            "sensors": {"type": "object"},
        },
    },
}


@dataclass
class Recording:
    """What was written: messages per channel, in the order of the log."""

    session_id: int
    messages: dict[str, int] = field(default_factory=dict)

    @property
    def events(self) -> int:
        return sum(n for topic, n in self.messages.items() if topic != READINGS)


def _schema(topic: str) -> bytes:
    spec = SCHEMAS[topic]
    schema = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": spec["title"],
        "description": spec["description"],
        "type": "object",
        "properties": {**_EVENT, **spec["properties"]},
        "required": list(_EVENT),
    }
    return json.dumps(schema).encode()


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
        names: re.Pattern[str] | None,
        metadata: dict[str, str],
    ) -> None:
        self.writer = Writer(output)
        self.writer.start(profile="", library=f"insitu {__version__}")
        self.writer.add_metadata("insitu.session", metadata)
        self.names = names  # every name the participant has had (app/research/scrub.py)
        self.channels: dict[str, int] = {}
        self.recording = Recording(session_id)

    def add(self, seq: int, at: datetime, kind: str, payload: dict[str, Any]) -> None:
        body = scrub.scrub(kind, payload, self.names)
        message = {"seq": seq, "type": kind, "at": at.isoformat(), **body}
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
                name=SCHEMAS[topic]["title"], encoding="jsonschema", data=_schema(topic)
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
        names = (await scrub.names_of(db, participant_code=code)).pattern(session.participant_id)
        metadata = {
            "session_id": str(session.id),
            "participant_code": code,
            "scenario": session.scenario,
            "condition": session.condition,
            "status": session.status,
            "started_at": ""
            if session.started_at is None
            else stamps.as_written(session.started_at, offset=stamps.with_offset(db)).isoformat(),
        }
        writer = RecordingWriter(output, session_id=session_id, names=names, metadata=metadata)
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
