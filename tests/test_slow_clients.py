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


class GoneSocket(StuckSocket):
    """A client that closed: the next send fails, as starlette's does on a closed socket."""

    async def send_text(self, text: str) -> None:
        self.sent += 1
        raise RuntimeError("the socket is closed")


async def test_a_replay_to_a_client_that_went_ends_with_its_writer() -> None:
    # Issue 31's row 5 at full scale: attackers that closed mid-replay left full queues that
    # nobody drained, and each replay waited on `queue.put` for ever, holding the socket's
    # reader and the server's shutdown. Queue of 4, a page of 20: the writer's first send fails,
    # it ends, and the replay stops instead of waiting for room.
    connection = Connection(GoneSocket(), queue_size=4)  # type: ignore[arg-type]
    connection.hold("session:1", after_seq=0)
    page = [{"type": "event", "seq": n, "event": {"type": "state"}} for n in range(1, 21)]
    replaying = asyncio.create_task(connection.replay("session:1", page, shaped=True))
    await asyncio.sleep(0)  # the replay fills the queue and waits for room
    assert connection.queue.full() and not replaying.done()
    connection.writer_task = asyncio.create_task(connection.writer())
    await asyncio.wait_for(replaying, timeout=2.0)
    assert connection.writer_task.done()


async def test_a_replay_waits_for_room_while_the_writer_sends() -> None:
    socket = ReadingSocket()
    connection = Connection(socket, queue_size=4)  # type: ignore[arg-type]
    connection.writer_task = asyncio.create_task(connection.writer())
    connection.hold("session:1", after_seq=0)
    page = [{"type": "event", "seq": n, "event": {"type": "state"}} for n in range(1, 21)]
    await asyncio.wait_for(connection.replay("session:1", page, shaped=True), timeout=2.0)
    for _ in range(10):
        await asyncio.sleep(0)
    assert socket.sent == 20  # every one, in the queue's room of 4
    connection.writer_task.cancel()
