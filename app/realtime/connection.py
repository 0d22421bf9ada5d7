"""One websocket client: a bounded outgoing queue and one writer task.

Events carry a per-channel `seq`; a connection never sends the same or an older one twice, so a
replay from the log and live events can overlap safely. A client whose queue fills up (it
cannot keep up) is dropped rather than allowed to stall anyone.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import Callable
from typing import Any

from starlette.websockets import WebSocket

QUEUE_SIZE = 2048


class Encoded(dict[str, Any]):
    """A message published to many clients, encoded to JSON once for all of them (issue 24:
    each subscriber used to encode the same event again). Never changed after publishing."""

    _text: str | None = None

    @property
    def text(self) -> str:
        if self._text is None:
            self._text = json.dumps(self, separators=(",", ":"))
        return self._text


SLOW_CLIENT_CLOSE = 1013  # "try again later"


class Connection:
    def __init__(self, websocket: WebSocket, *, queue_size: int = QUEUE_SIZE) -> None:
        self.websocket = websocket
        self.queue: asyncio.Queue[dict[str, Any] | None] = asyncio.Queue(queue_size)
        self.role: str | None = None
        self.staff_id: int | None = None
        self.dropped = False
        # The writer task, once started: a client too slow to drain its queue may also be stuck
        # mid-send, so dropping it cancels the writer and the endpoint then closes the socket.
        self.writer_task: asyncio.Task[None] | None = None
        self._last_seq: dict[str, int] = {}
        self._holding: dict[str, list[dict[str, Any]]] = {}
        self._shapes: dict[str, Callable[[dict[str, Any]], dict[str, Any] | None]] = {}

    # -- from the hub (never blocks) --------------------------------------------------------

    def push(self, channel: str, message: dict[str, Any]) -> None:
        held = self._holding.get(channel)
        if held is not None:
            held.append(message)
            return
        shaped = self._fresh(channel, message)
        if shaped is not None:
            self.send(shaped)

    def _fresh(self, channel: str, message: dict[str, Any]) -> dict[str, Any] | None:
        """The message as this client may see it, or None (already sent, or not for it)."""
        seq = message.get("seq")
        if isinstance(seq, int):
            if seq <= self._last_seq.get(channel, 0):
                return None
            self._last_seq[channel] = seq
        shape = self._shapes.get(channel)
        if shape is None or message.get("type") != "event":
            return message  # alerts and robot commands carry no one's data: nothing to shape
        return shape(message)

    def send(self, message: dict[str, Any]) -> None:
        """Queue a message; a full queue drops the client."""
        if self.dropped:
            return
        try:
            self.queue.put_nowait(message)
        except asyncio.QueueFull:
            self.dropped = True
            while not self.queue.empty():
                self.queue.get_nowait()
            self.queue.put_nowait(None)  # tells the writer to close
            if self.writer_task is not None:
                self.writer_task.cancel()  # it may be stuck sending to a client that reads nothing

    # -- subscribing with replay ------------------------------------------------------------

    def hold(
        self,
        channel: str,
        *,
        after_seq: int,
        shape: Callable[[dict[str, Any]], dict[str, Any] | None] | None = None,
    ) -> None:
        """Start buffering a channel's live events while its history is replayed."""
        self._holding[channel] = []
        self._last_seq[channel] = after_seq
        if shape is not None:
            self._shapes[channel] = shape

    async def replay(self, channel: str, messages: list[dict[str, Any]]) -> None:
        """Send logged events (waiting for room: a replay may be long), then the held live ones."""
        for message in messages:
            shaped = self._fresh(channel, message)
            if shaped is not None:
                await self.queue.put(shaped)
        for message in self._holding.pop(channel, []):
            shaped = self._fresh(channel, message)
            if shaped is not None:
                self.send(shaped)

    def forget(self, channel: str) -> None:
        self._holding.pop(channel, None)
        self._shapes.pop(channel, None)
        self._last_seq.pop(channel, None)

    # -- the writer -------------------------------------------------------------------------

    async def writer(self) -> None:
        while True:
            message = await self.queue.get()
            if message is None:
                await self.websocket.close(SLOW_CLIENT_CLOSE, "too slow: dropped")
                return
            if isinstance(message, Encoded):
                await self.websocket.send_text(message.text)
            else:
                await self.websocket.send_text(json.dumps(message, separators=(",", ":")))
