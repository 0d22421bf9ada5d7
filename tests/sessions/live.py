"""Test harness: the real server in this event loop, on the simulated clock, with a mock robot."""

from __future__ import annotations

import asyncio
import json
import socket
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from typing import Any

import httpx
import uvicorn
import websockets

from app.kit.clock import SimulatedClock
from app.main import create_app
from app.robot.mock import MockRobot
from tests.conftest import STAFF, make_settings


class CommandFailed(Exception):
    def __init__(self, error: dict[str, Any]) -> None:
        super().__init__(f"{error['code']}: {error['message']}")
        self.code = error["code"]


@dataclass
class Client:
    """A websocket client that keeps every event it receives."""

    socket: Any
    events: list[dict[str, Any]] = field(default_factory=list)
    results: dict[int, dict[str, Any]] = field(default_factory=dict)
    answers: list[dict[str, Any]] = field(default_factory=list)  # every answer, in order
    other: list[dict[str, Any]] = field(default_factory=list)
    _next: int = 1
    _reader: asyncio.Task[None] | None = None
    _arrived: asyncio.Event = field(default_factory=asyncio.Event)

    def start(self) -> None:
        self._reader = asyncio.create_task(self._read())

    async def _read(self) -> None:
        try:
            async for raw in self.socket:
                message = json.loads(raw)
                if message.get("type") == "event":
                    self.events.append(message)
                elif message.get("id") is not None and message["type"] in ("result", "error"):
                    self.results[message["id"]] = message
                    self.answers.append(message)
                else:
                    self.other.append(message)
                self._arrived.set()
        except websockets.ConnectionClosed:
            pass

    async def send_raw(self, text: str) -> None:
        await self.socket.send(text)

    async def call(self, type_: str, **body: Any) -> Any:
        message_id = self._next
        self._next += 1
        await self.socket.send(json.dumps({"id": message_id, "type": type_, **body}))
        answer = await self.wait(lambda: self.results.get(message_id))
        if answer["type"] == "error":
            raise CommandFailed(answer["error"])
        return answer["result"]

    async def wait(self, found: Callable[[], Any], limit_s: float = 5.0) -> Any:
        """Wait (real time) until `found()` is truthy; return it."""
        async with asyncio.timeout(limit_s):
            while True:
                value = found()
                if value:
                    return value
                self._arrived.clear()
                await self._arrived.wait()

    def of(self, kind: str) -> list[dict[str, Any]]:
        return [m["event"] for m in self.events if m["event"]["type"] == kind]

    def seqs(self) -> list[int]:
        return [m["seq"] for m in self.events]

    async def close(self) -> None:
        await self.socket.close()
        if self._reader is not None:
            await self._reader


@dataclass
class Server:
    url: str
    clock: SimulatedClock
    robot: MockRobot
    app: Any

    @asynccontextmanager
    async def client(self, **auth: Any) -> AsyncIterator[Client]:
        ws = await websockets.connect(self.url.replace("http", "ws") + "/ws", max_size=2**22)
        client = Client(ws)
        client.start()
        await client.call("auth", **auth)
        try:
            yield client
        finally:
            await client.close()

    async def token(self, role: Any) -> str:
        email, password = STAFF[role]
        async with httpx.AsyncClient(base_url=self.url) as http:
            answer = await http.post(
                "/api/auth/login", data={"username": email, "password": password}
            )
        return str(answer.json()["access_token"])

    async def advance(self, seconds: float, *, step: float = 0.5) -> None:
        """Move simulated time on, a tick at a time, letting the sockets drain between ticks."""
        for _ in range(round(seconds / step)):
            await self.clock.advance(step)
            await asyncio.sleep(0)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@asynccontextmanager
async def running_server(
    database_url: str,
    *,
    virtual_robot: bool = False,
    freeze_startup: bool = False,
    **settings: Any,
) -> AsyncIterator[Server]:
    """The server; its robot is a MockRobot, or the virtual robot page's channel.
    `freeze_startup`: its garbage collector as `insitu serve`'s (app/kit/collector.py)."""
    clock = SimulatedClock()
    robot = MockRobot()
    app = create_app(
        make_settings(database_url, **settings),
        clock=clock,
        robot_for=None if virtual_robot else (lambda _: robot),
        freeze_startup=freeze_startup,
    )
    port = _free_port()
    server = uvicorn.Server(
        uvicorn.Config(
            app,
            host="127.0.0.1",
            port=port,
            log_level="warning",
            lifespan="on",
            ws="websockets-sansio",
        )
    )
    serving = asyncio.create_task(server.serve())
    async with asyncio.timeout(10):
        while not server.started:
            if serving.done():
                serving.result()  # raises what stopped it
                raise RuntimeError("the server stopped before it started")
            await asyncio.sleep(0.01)
    try:
        yield Server(f"http://127.0.0.1:{port}", clock, robot, app)
    finally:
        server.should_exit = True
        await serving
