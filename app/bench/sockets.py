"""The load bench's client side: one websocket with commands, answers and pushed events."""

from __future__ import annotations

import asyncio
import json
import time
from typing import Any

import websockets


class Socket:
    """One websocket: commands with answers, and every pushed event with its arrival time."""

    def __init__(self, ws: Any) -> None:
        self.ws = ws
        self.next_id = 1
        self.waiting: dict[int, asyncio.Future[dict[str, Any]]] = {}
        self.events: list[tuple[float, dict[str, Any]]] = []
        self.on_event: Any = None
        self.size = 0  # of the frame being handled, in bytes (as text)
        self.ended = asyncio.Event()  # session_ended arrived
        self.reader = asyncio.create_task(self._read())

    async def _read(self) -> None:
        try:
            async for raw in self.ws:
                arrived = time.time()
                self.size = len(raw)
                message = json.loads(raw)
                if message.get("type") == "event":
                    self.events.append((arrived, message))
                    if message["event"]["type"] == "session_ended":
                        self.ended.set()
                    if self.on_event is not None:
                        self.on_event(arrived, message)
                elif message.get("id") in self.waiting:
                    self.waiting.pop(message["id"]).set_result(message)
        except websockets.ConnectionClosed as closed:
            # An unanswered command fails now, with the server's reason, not after its wait
            # (a socket closed for taking more than 10 s to sign in waited 180 s for nothing).
            for future in self.waiting.values():
                if not future.done():
                    future.set_exception(RuntimeError(f"socket closed: {closed}"))
            self.waiting.clear()

    async def call(self, type_: str, *, wait_s: float = 180.0, **body: Any) -> Any:
        # 180 s, not 30: at load 20 on two cores, a hundred sockets' auth and session starts
        # took longer than 30 s (issue 35); a slow answer is a figure, not a crash of the bench.
        message_id = self.next_id
        self.next_id += 1
        future: asyncio.Future[dict[str, Any]] = asyncio.get_running_loop().create_future()
        self.waiting[message_id] = future
        await self.ws.send(json.dumps({"id": message_id, "type": type_, **body}))
        answer = await asyncio.wait_for(future, wait_s)
        if answer["type"] == "error":
            raise RuntimeError(f"{type_}: {answer['error']['code']}: {answer['error']['message']}")
        return answer.get("result")

    async def close(self) -> None:
        await self.ws.close()
        await self.reader


async def signed_in(url: str, **auth: Any) -> Socket:
    """A socket opened and signed in at once."""
    socket = Socket(await websockets.connect(url, max_size=2**22))
    await socket.call("auth", **auth)
    return socket


def said(error: Exception) -> str:
    """A command's refusal as the server gave it, or that no answer came in time (an overloaded
    server: issue 35's sweep at 200 sessions on a loaded machine). A figure, not a crash."""
    if isinstance(error, websockets.ConnectionClosed):  # a server stalled past the keepalive
        return "closed: the socket closed"
    return str(error) if isinstance(error, RuntimeError) else "timeout: no answer in 180 s"
