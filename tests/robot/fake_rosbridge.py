"""A local websocket server speaking rosbridge v2 as rosbridge_suite's ROSBRIDGE_PROTOCOL.md does.

advertise, unadvertise, publish, subscribe, unsubscribe, call_service and service_response, with
the spec's error status for publishing on a topic nobody advertised. It can be a robot that
answers (a speaking topic that turns false after speech, service replies), one that never answers,
and one that drops every connection.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
from dataclasses import dataclass, field
from typing import Any

import websockets

SPEECH_S = 0.05  # how long the fake robot "speaks" before it says it has stopped


@dataclass
class FakeRosbridge:
    answers: bool = True  # False: a robot that takes everything and never replies
    speaking_topic: str | None = None  # published true, then false, after each speech message
    speech_topic: str = "/speech"
    failing_services: set[str] = field(default_factory=set)  # reply with result: false
    received: list[dict[str, Any]] = field(default_factory=list)
    advertised: dict[str, str] = field(default_factory=dict)
    subscribed: dict[str, str] = field(default_factory=dict)  # topic -> subscription id
    connections: int = 0
    _sockets: set[Any] = field(default_factory=set)
    _tasks: set[asyncio.Task[None]] = field(default_factory=set)
    _server: Any = None
    url: str = ""

    async def start(self) -> FakeRosbridge:
        self._server = await websockets.serve(self._serve, "127.0.0.1", 0)
        port = next(iter(self._server.sockets)).getsockname()[1]
        self.url = f"ws://127.0.0.1:{port}"
        return self

    async def stop(self) -> None:
        self._server.close()
        await self._server.wait_closed()

    async def drop(self) -> None:
        """Close every connection, as a robot that reboots or walks out of Wi-Fi range."""
        for socket in list(self._sockets):
            await socket.close()
        self.subscribed.clear()
        self.advertised.clear()

    def of(self, op: str) -> list[dict[str, Any]]:
        return [m for m in self.received if m["op"] == op]

    def published(self, topic: str) -> list[dict[str, Any]]:
        return [m["msg"] for m in self.of("publish") if m["topic"] == topic]

    async def send(self, topic: str, msg: dict[str, Any]) -> None:
        """Publish on a topic to every client subscribed to it."""
        if topic not in self.subscribed:
            return
        frame = json.dumps({"op": "publish", "topic": topic, "msg": msg})
        for socket in list(self._sockets):
            with contextlib.suppress(websockets.ConnectionClosed):
                await socket.send(frame)

    async def _serve(self, socket: Any) -> None:
        self.connections += 1
        self._sockets.add(socket)
        try:
            async for raw in socket:
                message = json.loads(raw)
                assert isinstance(message.get("op"), str), message  # spec 1: every message has op
                self.received.append(message)
                await self._handle(socket, message)
        except websockets.ConnectionClosed:
            pass
        finally:
            self._sockets.discard(socket)

    async def _handle(self, socket: Any, message: dict[str, Any]) -> None:
        op = message["op"]
        if op == "advertise":
            self.advertised[message["topic"]] = message["type"]
        elif op == "unadvertise":
            self.advertised.pop(message["topic"], None)
        elif op == "subscribe":
            self.subscribed[message["topic"]] = message.get("id", "")
        elif op == "unsubscribe":
            self.subscribed.pop(message["topic"], None)
        elif op == "publish":
            if message["topic"] not in self.advertised:  # spec 3.2.3: an error status, dropped
                status = {
                    "op": "status",
                    "level": "error",
                    "id": message.get("id"),
                    "msg": f"topic {message['topic']} does not exist",
                }
                await socket.send(json.dumps(status))
                return
            if self.answers and self.speaking_topic and message["topic"] == self.speech_topic:
                task = asyncio.get_running_loop().create_task(self._speak())
                self._tasks.add(task)
                task.add_done_callback(self._tasks.discard)
        elif op == "call_service" and self.answers:
            # As rosbridge_suite's call_service capability answers: on success `values` is the
            # response message (a dict of its fields); on failure the error's words, a string.
            failed = message["service"] in self.failing_services
            reply = {
                "op": "service_response",
                "id": message.get("id"),
                "service": message["service"],
                "values": f"Service {message['service']} failed: animation busy"
                if failed
                else {"success": True},
                "result": not failed,
            }
            await socket.send(json.dumps(reply))

    async def _speak(self) -> None:
        assert self.speaking_topic is not None
        await self.send(self.speaking_topic, {"data": True})
        await asyncio.sleep(SPEECH_S)
        await self.send(self.speaking_topic, {"data": False})


async def until(found: Any, limit_s: float = 3.0) -> None:
    """Wait (real time, on loopback) until `found()` is truthy: a publish has no reply to await,
    and what it changes (a subscription, a session's reading) signals nothing either."""
    async with asyncio.timeout(limit_s):
        # Nothing here to wait on but time: the conditions are other objects' state.
        while not found():  # noqa: ASYNC110
            await asyncio.sleep(0.005)
