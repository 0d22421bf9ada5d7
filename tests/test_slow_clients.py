"""A client that stops reading is dropped; the hub and everyone else carry on."""

from __future__ import annotations

import asyncio

from app.realtime.connection import Connection
from app.realtime.hub import Hub


class StuckSocket:
    """A websocket whose peer reads nothing: every send waits for ever."""

    def __init__(self) -> None:
        self.sent = 0
        self.closed = False

    async def send_text(self, text: str) -> None:
        self.sent += 1
        await asyncio.Event().wait()

    async def close(self, code: int, reason: str) -> None:
        self.closed = True


class ReadingSocket(StuckSocket):
    async def send_text(self, text: str) -> None:
        self.sent += 1


async def test_a_stalled_client_is_dropped_and_the_others_get_everything() -> None:
    hub = Hub()
    stuck = Connection(StuckSocket(), queue_size=8)  # type: ignore[arg-type]
    fine = Connection(ReadingSocket(), queue_size=8)  # type: ignore[arg-type]
    for connection in (stuck, fine):
        connection.writer_task = asyncio.create_task(connection.writer())
        hub.subscribe("session:1", connection)
    for seq in range(1, 201):
        hub.publish("session:1", {"type": "event", "seq": seq, "event": {}})  # never blocks
        await asyncio.sleep(0)  # the writers run between publications, as they would live
    assert (stuck.dropped and stuck.writer_task.cancelled()) or stuck.writer_task.done()
    assert stuck.queue.qsize() <= 1  # its backlog was let go: memory stays bounded
    assert not fine.dropped
    await asyncio.sleep(0)
    assert fine.websocket.sent == 200  # type: ignore[attr-defined]
    fine.writer_task.cancel()
