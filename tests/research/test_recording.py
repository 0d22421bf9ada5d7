"""A session's MCAP recording: every logged event once, in order, at the log's time, no names."""

from __future__ import annotations

import io
import json
import zipfile
from datetime import UTC

from jsonschema import Draft202012Validator
from mcap.reader import make_reader
from sqlalchemy import select

from app.auth.models import Role
from app.db import create_engine, create_sessionmaker
from app.research.recording import READINGS, TOPICS, write_session
from app.scenarios.c25k.state import C25K_SCHEMA
from app.sessions.models import Session, SessionEvent
from tests.research.test_export import get
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant


def read(data: bytes):
    reader = make_reader(io.BytesIO(data))
    return reader, list(reader.iter_messages(log_time_order=False))


async def test_a_session_recording_holds_every_event_once_in_order(database_url: str):
    async with running_server(database_url) as server:
        instructor = await server.token(Role.INSTRUCTOR)
        researcher = await server.token(Role.RESEARCHER)
        pid = await make_participant(server, instructor)
        async with server.client(token=instructor) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await server.advance(20)
            await tablet.call(
                "action.initiate", session_id=sid, action_type="time", style="positive"
            )
            await server.advance(2)
            await tablet.call("session.stop", session_id=sid, reason="end of the test")

        answer = await get(server, f"/api/export/sessions/{sid}/mcap", researcher)
        assert answer.status_code == 200, answer.text
        assert answer.headers["content-type"] == "application/x-mcap"
        async with server.app.state.sessionmaker() as db:
            logged = (
                await db.execute(
                    select(SessionEvent.seq, SessionEvent.at, SessionEvent.type)
                    .where(SessionEvent.session_id == sid)
                    .order_by(SessionEvent.seq)
                )
            ).all()
        reader, messages = read(answer.content)
        events = [(s, c, m) for s, c, m in messages if c.topic != READINGS]
        decoded = [json.loads(m.data) for _, _, m in events]
        # every event once, in the log's order, at the log's time, on its kind's channel
        assert [d["seq"] for d in decoded] == [seq for seq, _, _ in logged]
        assert [m.sequence for _, _, m in events] == [seq for seq, _, _ in logged]
        for (seq, at, kind), (_, channel, message), body in zip(
            logged, events, decoded, strict=True
        ):
            at = at if at.tzinfo else at.replace(tzinfo=UTC)
            expected_ns = round(at.timestamp() * 1e6) * 1000
            assert message.log_time == message.publish_time == expected_ns, seq
            assert body["type"] == kind
            assert channel.topic == TOPICS.get(kind, "/session")
            assert channel.message_encoding == "json"
        topics = {c.topic for _, c, _ in messages}
        assert {"/state", "/decision", "/robot", "/subtitle", "/session", READINGS} <= topics
        schemas = {s.name: json.loads(s.data) for s, _, _ in messages}
        assert all(s.encoding == "jsonschema" for s, _, _ in messages)
        (state_schema,) = [v["then"] for v in schemas["insitu.state"]["allOf"]]
        assert state_schema["properties"]["features"]["required"] == list(C25K_SCHEMA.names)
        # readings: one per state, with its heart rate
        states = [json.loads(m.data) for _, c, m in messages if c.topic == "/state"]
        readings = [json.loads(m.data) for _, c, m in messages if c.topic == READINGS]
        assert [r["heart_rate_bpm"] for r in readings] == [s["heart_rate_bpm"] for s in states]
        assert decoded[0]["type"] == "session_started" and decoded[-1]["type"] == "session_ended"
        # scrubbed as the other exports are: the name is gone from what the robot said too
        assert "display_name" not in decoded[0]
        assert all("Robin" not in m.data.decode() for _, _, m in messages)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == len(messages)
        (metadata,) = list(reader.iter_metadata())
        assert metadata.metadata["participant_code"] == "T01"
        assert "Robin" not in json.dumps(metadata.metadata)

        assert (
            await get(server, f"/api/export/sessions/{sid}/mcap", instructor)
        ).status_code == 403
        assert (await get(server, f"/api/export/sessions/{sid}/mcap", None)).status_code == 401
        assert (await get(server, "/api/export/sessions/9999/mcap", researcher)).status_code == 404
        assert (await get(server, "/api/export/sessions/0/mcap", researcher)).status_code == 422

        bundle = await get(server, "/api/export/bundle", researcher)
        with zipfile.ZipFile(io.BytesIO(bundle.content)) as archive:
            inside = archive.read(f"recordings/session-{sid}.mcap")
        assert [
            json.loads(m.data)["seq"] for _, c, m in read(inside)[1] if c.topic != READINGS
        ] == [seq for seq, _, _ in logged]


async def test_every_message_of_a_simulated_study_validates_against_schemas_requiring_its_fields(
    study_url: str,
):
    """Issue 34, item 6: the C25K sessions of `insitu simulate`, a tutored nonogram session and
    a companion user; each channel's schema requires the fields of each type it carries."""
    from app.research import channels

    engine = create_engine(study_url)
    sessionmaker = create_sessionmaker(engine)
    async with sessionmaker() as db:
        ids = list(await db.scalars(select(Session.id).order_by(Session.id)))
    seen: dict[str, int] = {}
    for sid in ids:
        output = io.BytesIO()
        assert await write_session(sessionmaker, sid, output) is not None
        reader, messages = read(output.getvalue())
        (metadata,) = list(reader.iter_metadata())
        assert metadata.metadata["started_at"].endswith("+00:00")  # main: no time zone
        validators = {}
        for schema, channel, message in messages:
            if channel.topic not in validators:
                spec = json.loads(schema.data)
                Draft202012Validator.check_schema(spec)
                validators[channel.topic] = Draft202012Validator(spec, format_checker=None)
            body = json.loads(message.data)
            kind = body["type"]
            errors = [e.message for e in validators[channel.topic].iter_errors(body)]
            assert errors == [], (kind, errors)
            if channel.topic != READINGS and kind not in seen:
                # a type the schemas know: its fields are required, not merely allowed
                assert kind in channels.EVENTS or kind == "session_started", kind
                for field in channels.EVENTS.get(kind, {}):
                    broken = {k: v for k, v in body.items() if k != field}
                    assert not validators[channel.topic].is_valid(broken), (kind, field)
                seen[kind] = 0
            if channel.topic == "/state":  # by name, for Foxglove's plots
                assert list(body["features"]) == list(C25K_SCHEMA.names)
            if channel.topic != READINGS:
                seen[kind] += 1
    await engine.dispose()
    assert {"state", "suggestion", "decision", "action_executed", "subtitle"} <= set(seen)
    assert {"move", "support_given", "puzzle_solved", "tutor_finished", "q_updated"} <= set(seen)
