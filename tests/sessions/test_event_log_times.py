"""A held event keeps its own tick's time (issue 34, item 2): a headless run batches state-only
ticks (`flush_every`, 120 in `insitu simulate`), and each was stamped with the flush's time."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import pytest
from sqlalchemy import select

from app.auth.models import Role
from app.db import create_engine
from app.learning.models import TrainingInstance
from app.learning.rewards import TrainingExample
from app.realtime.hub import Hub
from app.sessions.log import EventLog
from app.sessions.models import SessionEvent
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_batched_ticks_are_stamped_each_with_its_own_time(database_url: str) -> None:
    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.stop", session_id=sid)
    database = create_engine(database_url)
    log = EventLog(database, Hub(), sid, seq=1000, flush_every=4)  # nobody subscribed
    start = datetime(2026, 1, 5, 9, tzinfo=UTC)
    example = TrainingExample(learner="style", label="positive", reward=1, state=(0.5,) * 20)
    ticks = [  # three state-only ticks are held; the fourth teaches and flushes them all
        [("state", {"elapsed_s": 0.0}, ())],
        [("state", {"elapsed_s": 0.5}, ())],
        [("state", {"elapsed_s": 1.0}, ())],
        [("state", {"elapsed_s": 1.5}, ()), ("decision", {"elapsed_s": 1.5}, (example,))],
    ]
    for events in ticks:
        at = start + timedelta(seconds=events[0][1]["elapsed_s"])
        await log.commit(events, at=at, feature_schema_version=1)
    async with database.connect() as connection:
        stored = (
            await connection.execute(
                select(SessionEvent.at, SessionEvent.payload, SessionEvent.id)
                .where(SessionEvent.session_id == sid, SessionEvent.seq > 1000)
                .order_by(SessionEvent.seq)
            )
        ).all()
        taught = (
            await connection.execute(
                select(TrainingInstance.created_at, TrainingInstance.event_id).where(
                    TrainingInstance.session_id == sid
                )
            )
        ).all()
    await database.dispose()
    assert len(stored) == 5
    for at, payload, _ in stored:  # on main: every one at 09:00:01.5, the flush's time
        assert at.replace(tzinfo=UTC) - start == timedelta(seconds=payload["elapsed_s"])
    ((created, event_id),) = taught
    assert event_id == stored[-1][2]
    assert created.replace(tzinfo=UTC) == start + timedelta(seconds=1.5)
