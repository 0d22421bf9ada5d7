"""Issue 24: an event published to many clients is encoded to JSON once, not once per client."""

from __future__ import annotations

import asyncio
import json
from datetime import UTC, datetime

from app.realtime.connection import Connection
from app.realtime.hub import Hub
from app.sessions.log import channel, wire


class Socket:
    def __init__(self) -> None:
        self.sent: list[str] = []

    async def send_text(self, text: str) -> None:
        self.sent.append(text)


async def test_every_subscriber_sends_the_same_encoding_of_an_event():
    hub = Hub()
    sockets = [Socket() for _ in range(3)]
    connections = [Connection(s) for s in sockets]  # type: ignore[arg-type]
    writers = [asyncio.create_task(c.writer()) for c in connections]
    for c in connections:
        hub.subscribe(channel(7), c)
    event = wire(
        session_id=7, seq=1, at=datetime(2026, 1, 5, tzinfo=UTC), type="state", payload={"x": 1}
    )
    hub.publish(channel(7), event)
    await asyncio.sleep(0.01)
    for w in writers:
        w.cancel()
    texts = [s.sent[0] for s in sockets]
    assert all(t is texts[0] for t in texts)  # one string, encoded once
    assert json.loads(texts[0]) == {
        "type": "event",
        "seq": 1,
        "event": {"session_id": 7, "type": "state", "at": "2026-01-05T00:00:00+00:00", "x": 1},
    }
