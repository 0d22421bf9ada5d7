"""uvicorn's websocket protocol, with a keepalive that a long replay to a slow client survives.

At the full scale of issue 31's row 5 on a loaded machine, all 31 replaying sockets were reset
before their replays ended. Two things of uvicorn's did it, each enough alone:

- **Pongs were not heard while a command ran.** uvicorn stops reading a socket after each
  message until the app takes it, and the app runs a command inline (app/realtime/endpoints.py):
  while `session.subscribe` queued its replay (tens of seconds, 31 replays sharing the loop's
  turns), the client's pong sat unread and uvicorn closed the socket at its deadline (ping every
  20 s, pong within 20 s). Here reading goes on while the app holds fewer than
  `UNREAD_MESSAGES` of the client's messages, so a pong is heard; past that, reading pauses as
  before (a client cannot make the server buffer its frames without bound).
- **A ping waited behind the whole replay.** TCP's flow control did not hold the server back:
  the client's kernel took the whole 2.4 MB log into its receive buffer at once (Linux grows it
  up to `tcp_rmem`'s 32 MB), so a ping sent then was answered only once the client had read
  2.4 MB, 40 s and more for a slow client; its own keepalive gave up the same way. Here the
  server keeps at most `UNREAD_BYTES` sent that the client is not known to have read: after each
  half of it a ping goes behind the data, and its pong says the client read that far; a send
  past the bound waits for it. A ping of the keepalive is then never behind more than that, and
  at its deadline a client that has read on since is waited for another `ping_timeout`, one that
  read nothing is closed.

A client that reads nothing is closed at the keepalive's deadline, as by uvicorn, holding no
more than `UNREAD_BYTES` of what it asked for.
"""

from __future__ import annotations

import asyncio
import struct
from collections import deque
from typing import Any

from uvicorn.protocols.websockets.websockets_sansio_impl import WebSocketsSansIOProtocol
from websockets.exceptions import InvalidState

UNREAD_MESSAGES = 4  # the client's messages the app has not taken yet, before reading pauses
UNREAD_BYTES = 256 * 1024  # sent, and not yet known to be read by the client (characters)
_MARK = struct.Struct("!cQ")  # our pings' payload: b"r", then the characters sent before it


class PatientWebSockets(WebSocketsSansIOProtocol):
    """The websocket protocol `insitu serve` gives uvicorn (`ws=`)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.sent = 0  # characters of text (bytes of binary) sent in messages
        self.read = 0  # of those, known to be read: a pong answered a ping sent after them
        self.read_at_ping = 0  # `read` when the keepalive's ping went
        self._marks: deque[tuple[bytes, int]] = deque()  # our pings in flight, and `sent` then
        self._marked = 0
        self._caught_up = asyncio.Event()

    # -- reading ---------------------------------------------------------------------------

    def send_receive_event_to_app(self) -> None:
        paused = self.read_paused
        super().send_receive_event_to_app()  # pauses reading: uvicorn's one message at a time
        if not paused and self.read_paused and self.queue.qsize() < UNREAD_MESSAGES:
            self.read_paused = False
            self.transport.resume_reading()

    def handle_pong(self, event: Any) -> None:
        data = bytes(event.data)
        for number, (payload, sent) in enumerate(self._marks):
            if payload == data:  # it, and every ping before it, answered
                self.read = max(self.read, sent)
                for _ in range(number + 1):
                    self._marks.popleft()
                self._caught_up.set()
                break
        super().handle_pong(event)  # the keepalive's own pong

    # -- sending ---------------------------------------------------------------------------

    def _mark(self) -> None:
        """A ping behind what was sent so far: its pong says the client read that far."""
        if self._marked == self.sent or self.close_sent or self.transport.is_closing():
            return
        payload = _MARK.pack(b"r", self.sent)
        try:
            self.conn.send_ping(payload)
        except InvalidState:
            return
        self.transport.write(b"".join(self.conn.data_to_send()))
        self._marks.append((payload, self.sent))
        self._marked = self.sent

    def _going(self) -> bool:
        return self.close_sent or self.disconnected or self.transport.is_closing()

    async def send(self, message: Any) -> None:
        if message["type"] != "websocket.send":
            await super().send(message)
            return
        while self.sent - self.read > UNREAD_BYTES and not self._going():
            self._mark()
            self._caught_up.clear()
            await self._caught_up.wait()
        data = message.get("text")
        if data is None:
            data = message.get("bytes") or b""
        await super().send(message)
        self.sent += len(data)
        if self.sent - self._marked >= UNREAD_BYTES // 2:
            self._mark()

    # -- the keepalive ---------------------------------------------------------------------

    def send_keepalive_ping(self) -> None:
        self.read_at_ping = self.read
        super().send_keepalive_ping()

    def keepalive_timeout(self) -> None:
        if self.read > self.read_at_ping and self.ping_timeout:
            # It read on since the ping (our pongs came back): its keepalive pong is behind that.
            self.read_at_ping = self.read
            self.pong_timer = self.loop.call_later(self.ping_timeout, self.keepalive_timeout)
            return
        super().keepalive_timeout()
        self._caught_up.set()  # a send waiting for the client goes on, and finds it closed

    def connection_lost(self, exc: Exception | None) -> None:
        super().connection_lost(exc)
        self._caught_up.set()
