"""A session's MCAP recording: every logged event once, in order, at the log's time, no names."""

from __future__ import annotations

import io
import json
import zipfile
from datetime import UTC

from mcap.reader import make_reader
from sqlalchemy import select

from app.auth.models import Role
from app.research.recording import READINGS, TOPICS
from app.sessions.models import SessionEvent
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
        assert schemas["insitu.state"]["properties"]["features"]["maxItems"] == 20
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
