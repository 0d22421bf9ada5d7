"""A small asyncio client of the rosbridge v2 protocol over `websockets`.

rosbridge_suite's ROSBRIDGE_PROTOCOL.md: JSON objects with an `op`; we send `advertise`,
`publish`, `subscribe`, `unsubscribe` and `call_service`, and read `publish` (a subscribed
topic's message), `service_response` and `status`. Not roslibpy: it runs Twisted's reactor in a
thread, which a process can start only once (tests and reconnects open many connections) and
which hands every message to another thread than the server's event loop.

The connection is opened on first use and again after it drops; what was advertised and
subscribed is sent again on each new connection. Whatever waits on a connection that drops is
failed with ConnectionError at once, never left to hang.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import logging
from collections.abc import Callable, Iterator
from typing import Any

import websockets

log = logging.getLogger("insitu.robot.ros")
# One FacialActionUnits message is about 2 KiB; nothing insitu reads is near 1 MiB.
MAX_MESSAGE_BYTES = 1024 * 1024
MAX_WAITERS = 256  # pending service calls and topic waits; past this a robot is not answering

Message = dict[str, Any]


class ServiceFailed(RuntimeError):
    """A service answered with `result: false`."""


class Rosbridge:
    def __init__(self, url: str, *, connect_timeout_s: float = 3.0) -> None:
        self.url = url
        self.connect_timeout_s = connect_timeout_s
        self._socket: Any = None
        self._reader: asyncio.Task[None] | None = None
        self._connecting = asyncio.Lock()
        self._ids = itertools.count(1)
        self._advertised: dict[str, str] = {}  # topic -> type
        self._subscribed: dict[str, tuple[str, Callable[[Message], None]]] = {}
        self._calls: dict[str, asyncio.Future[Any]] = {}
        self._waits: dict[str, list[tuple[Callable[[Message], bool], asyncio.Future[Message]]]] = {}
        self.connections = 0  # how many times it has connected, for tests and the log

    @property
    def connected(self) -> bool:
        return self._socket is not None

    async def _connect(self) -> Any:
        async with self._connecting:
            if self._socket is not None:
                return self._socket
            socket = await asyncio.wait_for(
                websockets.connect(self.url, max_size=MAX_MESSAGE_BYTES, open_timeout=None),
                self.connect_timeout_s,
            )
            self.connections += 1
            for topic, type_ in self._advertised.items():
                await socket.send(
                    _frame(op="advertise", id=self._id("advertise"), topic=topic, type=type_)
                )
            for topic, (type_, _) in self._subscribed.items():
                await socket.send(_subscribe(topic, type_))
            self._socket = socket
            self._reader = asyncio.create_task(self._read(socket), name="rosbridge-reader")
            return socket

    async def connect(self) -> None:
        """Open the connection now (commands open it themselves when they need it)."""
        await self._connect()

    async def _send(self, message: Message) -> None:
        socket = await self._connect()
        try:
            await socket.send(json.dumps(message, separators=(",", ":")))
        except websockets.ConnectionClosed as error:
            self._lost(socket)
            raise ConnectionError(f"rosbridge at {self.url} closed the connection") from error

    async def advertise(self, topic: str, type_: str) -> None:
        """Say we publish on a topic (once; again on every new connection)."""
        if self._advertised.get(topic) == type_ and self.connected:
            return
        self._advertised[topic] = type_
        if self._socket is None:
            await self._connect()  # advertises everything in _advertised
            return
        message = {"op": "advertise", "id": self._id("advertise"), "topic": topic, "type": type_}
        await self._send(message)

    async def publish(self, topic: str, type_: str, msg: Message) -> None:
        await self.advertise(topic, type_)
        await self._send({"op": "publish", "id": self._id("publish"), "topic": topic, "msg": msg})

    async def subscribe(self, topic: str, type_: str, callback: Callable[[Message], None]) -> None:
        """Have every message on a topic passed to `callback` (from the reader; keep it short)."""
        if self._subscribed.get(topic) == (type_, callback) and self.connected:
            return
        self._subscribed[topic] = (type_, callback)
        if self._socket is None:
            await self._connect()  # subscribes to everything in _subscribed
        else:
            await self._send(json.loads(_subscribe(topic, type_)))

    async def unsubscribe(self, topic: str) -> None:
        if self._subscribed.pop(topic, None) is not None and self._socket is not None:
            await self._send({"op": "unsubscribe", "id": f"subscribe:{topic}", "topic": topic})

    async def call_service(self, service: str, args: list[Any], *, type_: str | None = None) -> Any:
        """Call a service and wait for its `service_response`; its `values` (the response
        message's fields, a dict, as rosbridge_suite answers)."""
        call_id = self._id(f"call_service:{service}")
        future = self._register(self._calls, call_id)
        message: Message = {"op": "call_service", "id": call_id, "service": service, "args": args}
        if type_ is not None:
            # Not in ROSBRIDGE_PROTOCOL.md's table, but rosbridge servers in C++ need it to
            # build the request (rosbridge_suite's Python server reads and ignores it).
            message["type"] = type_
        try:
            await self._send(message)
            return await future
        finally:
            self._calls.pop(call_id, None)

    @contextlib.contextmanager
    def expecting(
        self, topic: str, matches: Callable[[Message], bool]
    ) -> Iterator[asyncio.Future[Message]]:
        """A future for the next message on a subscribed topic that `matches`, registered at
        once (a reply that comes before anyone awaits is not missed) and dropped on leaving;
        the caller bounds the wait."""
        if sum(len(w) for w in self._waits.values()) + len(self._calls) >= MAX_WAITERS:
            raise ConnectionError(f"{MAX_WAITERS} commands wait on rosbridge already")
        future: asyncio.Future[Message] = asyncio.get_running_loop().create_future()
        waiting = self._waits.setdefault(topic, [])
        entry = (matches, future)
        waiting.append(entry)
        try:
            yield future
        finally:
            waiting.remove(entry)
            future.cancel()

    async def close(self) -> None:
        socket = self._socket
        if socket is not None:
            self._lost(socket)
            await socket.close()
        if self._reader is not None:
            self._reader.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._reader

    # -- inside --------------------------------------------------------------------------------

    def _id(self, what: str) -> str:
        return f"insitu:{what}:{next(self._ids)}"

    def _register(self, table: dict[str, asyncio.Future[Any]], key: str) -> asyncio.Future[Any]:
        if sum(len(w) for w in self._waits.values()) + len(self._calls) >= MAX_WAITERS:
            raise ConnectionError(f"{MAX_WAITERS} commands wait on rosbridge already")
        future: asyncio.Future[Any] = asyncio.get_running_loop().create_future()
        table[key] = future
        return future

    async def _read(self, socket: Any) -> None:
        try:
            async for raw in socket:
                self._receive(raw)
        except websockets.ConnectionClosed:
            pass
        finally:
            self._lost(socket)

    def _receive(self, raw: str | bytes) -> None:
        try:
            message = json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError):
            log.warning("rosbridge sent a frame that is not JSON (%d bytes)", len(raw))
            return
        if not isinstance(message, dict):
            return
        op = message.get("op")
        if op == "publish" and isinstance(message.get("msg"), dict):
            self._published(str(message.get("topic")), message["msg"])
        elif op == "service_response":
            future = self._calls.get(str(message.get("id")))
            if future is not None and not future.done():
                if message.get("result") is False:
                    # rosbridge_suite's call_service puts the error's words in `values`
                    # (str(exc)); a service's words, never ours, so no speech: bounded only.
                    why = message.get("values")
                    said = f": {why[:200]}" if isinstance(why, str) and why else ""
                    failed = ServiceFailed(f"{message.get('service')} answered result=false{said}")
                    future.set_exception(failed)
                else:
                    future.set_result(message.get("values"))
        elif op == "status" and message.get("level") == "error":
            # rosbridge's error status for one of our operations (an unknown type, say).
            # Only the id: the message may quote what we sent, and speech holds names.
            log.warning("rosbridge answered %s with an error status", message.get("id"))
            future = self._calls.get(str(message.get("id")))
            if future is not None and not future.done():
                future.set_exception(ServiceFailed(str(message.get("msg"))[:200]))

    def _published(self, topic: str, msg: Message) -> None:
        subscribed = self._subscribed.get(topic)
        if subscribed is not None:
            try:
                subscribed[1](msg)
            except Exception:  # one bad sensor message must not end the reader
                log.exception("handling a message on %s failed", topic)
        for matches, future in list(self._waits.get(topic, ())):
            if not future.done() and matches(msg):
                future.set_result(msg)

    def _lost(self, socket: Any) -> None:
        if self._socket is not socket:
            return
        self._socket = None
        lost = ConnectionError(f"the connection to rosbridge at {self.url} was lost")
        for future in self._calls.values():
            if not future.done():
                future.set_exception(lost)
        for waiting in self._waits.values():
            for _, future in waiting:
                if not future.done():
                    future.set_exception(lost)


def _frame(**fields: Any) -> str:
    return json.dumps(fields, separators=(",", ":"))


def _subscribe(topic: str, type_: str) -> str:
    # The id lets a later unsubscribe name this subscription alone (spec 3.2.4).
    return _frame(op="subscribe", id=f"subscribe:{topic}", topic=topic, type=type_)
