"""One websocket client: a bounded outgoing queue and one writer task.

Events carry a per-channel `seq`; a connection never sends the same or an older one twice, so a
replay from the log and live events can overlap safely. A client whose queue fills up (it
cannot keep up) is dropped rather than allowed to stall anyone.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import Any

from starlette.websockets import WebSocket, WebSocketState

from app.kit import jsontext

QUEUE_SIZE = 2048
# Every frame's encoder (orjson: a state event in ~7 µs where `json` took ~95, issue 35).
encode = jsontext.dumps


class Encoded(dict[str, Any]):
    """A message published to many clients, encoded to JSON once for all of them (issue 24:
    each subscriber used to encode the same event again). Never changed after publishing."""

    _text: str | None = None
    # What a client shows of this message, where one message shows what another did (a kiosk's
    # state: the whole seconds on its clocks): a live message that shows what the last one sent
    # on its channel showed is not sent (issue 35). None: always sent.
    shows: Hashable | None = None

    @property
    def text(self) -> str:
        if self._text is None:
            self._text = encode(self)
        return self._text

    def derived(self, key: Hashable, make: Callable[[], Encoded | None]) -> Encoded | None:
        """A shape of this message (a kiosk's view of it), made and encoded once for every
        client it goes to, not once a client."""
        memo: dict[Hashable, Encoded | None] = self.__dict__.setdefault("_derived", {})
        if key not in memo:
            memo[key] = make()
        return memo[key]


# A writer with a full queue (a replay: up to 2,048 messages) would send them all in one turn
# of the loop, since neither `queue.get` nor a send that fits the socket's buffer suspends;
# 40 of them held the live sessions' ticks for seconds (issue 31). It yields every 8: 20
# replaying writers at 64 a turn made turns of 1,280 sends, 0.3-0.6 s on two loaded cores.
WRITES_PER_TURN = 8
SLOW_CLIENT_CLOSE = 1013  # "try again later"
# Every client sends `auth` as its first frame, right after the handshake; 10 s is ample on a
# slow gym network, and an anonymous socket costs a task and a queue for no more than that.
AUTH_DEADLINE_S = 10.0
# Closed because authentication ended: no `auth` in time, or the token expired.
UNAUTHENTICATED_CLOSE = 4001
# Closed because the authority was withdrawn: the account was removed or its role changed,
# the device was revoked.
REVOKED_CLOSE = 4003
# Refused at auth: its account or device has as many open sockets as it may (like HTTP's 429).
TOO_MANY_CLOSE = 4029


@dataclass(frozen=True, slots=True)
class Close:
    """Tells the writer to close the socket with this code and reason."""

    code: int
    reason: str


@dataclass
class LogBudget:
    """At most `burst` tracebacks per `window_s` per connection: one client cannot fill the log
    (before this, an anonymous client wrote 30.5 MB in 10 s)."""

    burst: int = 5
    window_s: float = 60.0
    clock: Callable[[], float] = time.monotonic
    suppressed: int = 0
    _times: list[float] = field(default_factory=list)

    def allow(self) -> bool:
        now = self.clock()
        self._times = [t for t in self._times if now - t < self.window_s]
        if len(self._times) >= self.burst:
            self.suppressed += 1
            return False
        self._times.append(now)
        return True


class Connection:
    def __init__(self, websocket: WebSocket, *, queue_size: int = QUEUE_SIZE) -> None:
        self.websocket = websocket
        self.queue: asyncio.Queue[dict[str, Any] | Close] = asyncio.Queue(queue_size)
        self.role: str | None = None
        self.staff_id: int | None = None
        self.device_id: int | None = None  # a paired kiosk's, a robot's or a sensor's
        # When the staff token expires (epoch seconds) and the account's token key it carries:
        # each command re-checks both (app/auth/principals.py).
        self.expires_at: float | None = None
        self.token_key: str | None = None
        self.log_budget = LogBudget()
        self.dropped = False
        # The writer task, once started: a client too slow to drain its queue may also be stuck
        # mid-send, so dropping it cancels the writer and the endpoint then closes the socket.
        self.writer_task: asyncio.Task[None] | None = None
        self._last_seq: dict[str, int] = {}
        self._holding: dict[str, list[dict[str, Any]]] = {}
        self._shapes: dict[str, Callable[[dict[str, Any]], dict[str, Any] | None]] = {}
        self._shown: dict[str, Hashable] = {}  # per channel, what the last message sent shows

    @property
    def open(self) -> bool:
        """Whether the client is still there: not dropped, its socket connected both ways."""
        socket = self.websocket
        return (
            socket is not None
            and not self.dropped
            and socket.client_state == WebSocketState.CONNECTED
            and socket.application_state == WebSocketState.CONNECTED
        )

    # -- from the hub (never blocks) --------------------------------------------------------

    def push(self, channel: str, message: dict[str, Any]) -> None:
        held = self._holding.get(channel)
        if held is not None:
            held.append(message)
            return
        shaped = self._fresh(channel, message)
        if shaped is not None:
            self.send(shaped)

    def _fresh(
        self, channel: str, message: dict[str, Any], *, shaped: bool = False
    ) -> dict[str, Any] | None:
        """The message as this client may see it, or None (already sent, or not for it)."""
        seq = message.get("seq")
        if isinstance(seq, int):
            if seq <= self._last_seq.get(channel, 0):
                return None
            self._last_seq[channel] = seq
        shape = None if shaped else self._shapes.get(channel)
        if shape is None or message.get("type") != "event":
            return message  # alerts and robot commands carry no one's data: nothing to shape
        fresh = shape(message)
        shows = getattr(fresh, "shows", None)
        if shows is not None:
            if self._shown.get(channel) == shows:
                return None  # it would show what the client shows already
            self._shown[channel] = shows
        return fresh

    def send(self, message: dict[str, Any]) -> None:
        """Queue a message; a full queue drops the client."""
        if self.dropped:
            return
        try:
            self.queue.put_nowait(message)
        except asyncio.QueueFull:
            self.close(SLOW_CLIENT_CLOSE, "too slow: dropped")
            if self.writer_task is not None:
                self.writer_task.cancel()  # it may be stuck sending to a client that reads nothing

    def close(self, code: int, reason: str) -> None:
        """Send nothing more and close the socket (the endpoint's loop ends with the writer)."""
        self.dropped = True
        while not self.queue.empty():
            self.queue.get_nowait()
        self.queue.put_nowait(Close(code, reason))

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
        self._shown.pop(channel, None)  # a new subscription starts from a full view
        if shape is not None:
            self._shapes[channel] = shape

    def shape_of(self, channel: str) -> Callable[[dict[str, Any]], dict[str, Any] | None] | None:
        """What this client may see of a channel's events (None: all of them)."""
        return self._shapes.get(channel)

    async def replay(
        self,
        channel: str,
        messages: list[dict[str, Any]],
        *,
        more: bool = False,
        shaped: bool = False,
    ) -> None:
        """Send logged events (waiting for room: a replay may be long), then the held live ones,
        unless `more` pages of the log follow. `shaped`: already as this client may see them."""
        for message in messages:
            fresh = self._fresh(channel, message, shaped=shaped)
            if fresh is not None and not await self._queued_when_room(fresh):
                return  # the socket is going: nobody will send the rest
        if more:
            return
        for message in self._holding.pop(channel, []):
            live = self._fresh(channel, message)
            if live is not None:
                self.send(live)

    async def _queued_when_room(self, message: dict[str, Any]) -> bool:
        """Queue the message once there is room; False if the socket goes first (dropped, or its
        writer ended: a client that closed mid-replay left a full queue nobody drains, and the
        replay waited on it for ever, and with it the socket's reader and the server's
        shutdown)."""
        if self.dropped:
            return False
        try:
            self.queue.put_nowait(message)
            return True
        except asyncio.QueueFull:
            pass
        writer = self.writer_task
        if writer is None:  # no writer yet (a test's connection): wait for room
            await self.queue.put(message)
            return True
        put = asyncio.ensure_future(self.queue.put(message))
        try:
            await asyncio.wait((put, writer), return_when=asyncio.FIRST_COMPLETED)
        finally:
            if not put.done():
                put.cancel()
        return put.done() and not put.cancelled() and not self.dropped

    def forget(self, channel: str) -> None:
        self._holding.pop(channel, None)
        self._shapes.pop(channel, None)
        self._shown.pop(channel, None)
        self._last_seq.pop(channel, None)

    # -- the writer -------------------------------------------------------------------------

    def _auth_deadline(self) -> None:
        if self.role is None and not self.dropped:
            self.close(UNAUTHENTICATED_CLOSE, f"no auth within {AUTH_DEADLINE_S:g} s")

    async def writer(self) -> None:
        # A timer, not a timeout on each read: the writer's pace is the same before auth.
        deadline = asyncio.get_running_loop().call_later(AUTH_DEADLINE_S, self._auth_deadline)
        sent = 0
        try:
            while True:
                sent += 1
                if sent % WRITES_PER_TURN == 0:
                    await asyncio.sleep(0)  # let the ticks in between (see WRITES_PER_TURN)
                message = await self.queue.get()
                if isinstance(message, Close):
                    self.dropped = True
                    await self.websocket.close(message.code, message.reason)
                    return
                if isinstance(message, Encoded):
                    await self.websocket.send_text(message.text)
                else:
                    await self.websocket.send_text(encode(message))
        finally:
            deadline.cancel()
