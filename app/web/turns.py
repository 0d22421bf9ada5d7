"""At most a few new requests start per turn of the event loop, so a live session's next step
never queues behind a burst of them.

asyncio runs every callback that is ready in one turn, first come first served. A burst of 100
sign-ins arriving at once makes 100 request tasks whose steps fill one turn after another; each
of a live state's steps (the tick's timer, the committed write coming back from its thread, the
publish, the socket's writer) waits out a whole such turn. On the gym's two cores under load one
turn of 230 callbacks took 0.6 s, and the state arrived 1.6 s after the one before (issue 31,
row 2). Here each request waits, before anything of it runs, for a place among `PER_TURN` that
are handed out once per turn: a burst goes in a few at a time, every turn stays short, and the
live session's steps are interleaved between them. Nothing is held while a request waits for its
client, the database or a worker (unlike a semaphore over the whole request, which 8 clients
sending their bodies slowly would fill), and nothing is refused: a burst only takes a few more
turns to go in. Websockets' handshakes take a place too; their messages do not.
"""

from __future__ import annotations

import asyncio
from collections import deque

from starlette.types import ASGIApp, Receive, Scope, Send

PER_TURN = 4  # requests let in per turn: a sign-in's first step is ~1.5 ms of a loaded core


class Turns:
    """Places for requests, `per_turn` of them each turn of the running loop."""

    def __init__(self, per_turn: int = PER_TURN) -> None:
        self.per_turn = per_turn
        self._left = per_turn
        self._waiting: deque[asyncio.Future[None]] = deque()
        self._refill_due = False

    async def take(self) -> None:
        """Returns at once while this turn has places left; otherwise at a later turn."""
        if self._left > 0 and not self._waiting:
            self._left -= 1
            self._refill_next_turn()
            return
        place = asyncio.get_running_loop().create_future()
        self._waiting.append(place)
        self._refill_next_turn()
        await place

    def _refill_next_turn(self) -> None:
        if not self._refill_due:
            self._refill_due = True
            # call_soon from a callback of this turn runs in the next one, after the timers and
            # I/O that became ready meanwhile: the live session's steps come first
            asyncio.get_running_loop().call_soon(self._refill)

    def _refill(self) -> None:
        self._refill_due = False
        self._left = self.per_turn
        while self._left > 0 and self._waiting:
            place = self._waiting.popleft()
            if not place.done():  # its client gave up (the task was cancelled)
                place.set_result(None)
                self._left -= 1
        if self._waiting or self._left < self.per_turn:
            self._refill_next_turn()


class TurnsMiddleware:
    def __init__(self, app: ASGIApp, per_turn: int = PER_TURN) -> None:
        self.app = app
        self.turns = Turns(per_turn)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] in ("http", "websocket"):
            await self.turns.take()
        await self.app(scope, receive, send)
