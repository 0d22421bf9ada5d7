"""The hub across processes: publications travel through Redis pub/sub to every server process.

Chosen over streams because the log in the database already is the durable, replayable record
(a client that reconnects is replayed from it by `seq`); the live path only has to fan events
out, in order, to whoever is connected now, which is what pub/sub does.

`publish` stays synchronous and non-blocking, as the domain expects: messages queue for one
publisher task, which sends them in order (pipelined); one listener task receives every
`<prefix>:*` message, this process's included, and hands it to the local subscribers. Local
delivery therefore takes the same path as remote delivery, and every process sees one order.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import uuid
from collections.abc import Awaitable, Callable
from typing import Any

import redis.asyncio as redis

from app.kit.tasks import never_silent
from app.realtime.hub import Hub

log = logging.getLogger("insitu.realtime")
RPC = "rpc"  # session commands, to whichever process runs the session
REPLY = "reply:"  # answers, to the process that asked (reply:<process id>)
RELAY_TIMEOUT_S = 2.0


class RedisHub(Hub):
    def __init__(self, url: str, *, prefix: str = "insitu") -> None:
        super().__init__()
        self.url = url
        self.prefix = prefix
        self._client: redis.Redis | None = None
        self._outbox: asyncio.Queue[tuple[str, str]] = asyncio.Queue()
        self._tasks: list[asyncio.Task[None]] = []
        self._ready = asyncio.Event()
        self.process_id = uuid.uuid4().hex
        self._replies: dict[str, asyncio.Future[dict[str, Any]]] = {}
        # Runs a relayed command here: set by the app (the websocket registry, bound to it).
        self.executor: Callable[..., Awaitable[dict[str, Any] | None]] | None = None
        self._serving: set[asyncio.Task[None]] = set()

    async def start(self) -> None:
        self._client = redis.from_url(self.url)
        pubsub = self._client.pubsub()
        await pubsub.psubscribe(f"{self.prefix}:*")
        self._tasks = [
            asyncio.create_task(self._listen(pubsub), name="redis-hub-listen"),
            asyncio.create_task(self._send(), name="redis-hub-send"),
        ]
        for task in self._tasks:
            task.add_done_callback(never_silent)
        self._ready.set()

    @property
    def client(self) -> redis.Redis:
        """The connection, for the state processes share (sign-in limits, pairing codes)."""
        assert self._client is not None, "the hub is not started"
        return self._client

    async def ping(self, *, timeout_s: float = 1.0) -> bool:
        """Whether Redis answers, within `timeout_s` (the readiness check)."""
        if self._client is None:
            return False
        try:
            return bool(await asyncio.wait_for(self._client.ping(), timeout_s))
        except (TimeoutError, redis.RedisError, OSError):
            return False

    async def stop(self) -> None:
        for task in self._tasks:
            task.cancel()
        for task in self._tasks:
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await task
        if self._client is not None:
            await self._client.aclose()

    def publish(self, channel: str, message: dict[str, Any]) -> None:
        self._outbox.put_nowait((f"{self.prefix}:{channel}", json.dumps(message)))

    async def _send(self) -> None:
        assert self._client is not None
        while True:
            batch = [await self._outbox.get()]
            while not self._outbox.empty():
                batch.append(self._outbox.get_nowait())
            async with self._client.pipeline(transaction=False) as pipe:
                for name, data in batch:
                    pipe.publish(name, data)
                await pipe.execute()

    # -- commands for sessions another process runs -------------------------------------------

    async def relay(
        self, command: dict[str, Any], *, role: str | None, staff_id: int | None
    ) -> dict[str, Any]:
        """Ask every other process to run a session command; the one that runs the session
        answers. None answering in time means no process runs it."""
        request = uuid.uuid4().hex
        future: asyncio.Future[dict[str, Any]] = asyncio.get_running_loop().create_future()
        self._replies[request] = future
        self.publish(
            RPC,
            {
                "request": request,
                "from": self.process_id,
                "command": command,
                "role": role,
                "staff_id": staff_id,
            },
        )
        try:
            return await asyncio.wait_for(future, RELAY_TIMEOUT_S)
        except TimeoutError:
            session = command.get("session_id")
            return {
                "type": "error",
                "error": {"code": "not_found", "message": f"no live session {session} anywhere"},
            }
        finally:
            self._replies.pop(request, None)

    def _request(self, payload: dict[str, Any]) -> None:
        if payload.get("from") == self.process_id or self.executor is None:
            return
        task = asyncio.create_task(self._serve(payload))
        self._serving.add(task)
        task.add_done_callback(self._serving.discard)

    async def _serve(self, payload: dict[str, Any]) -> None:
        assert self.executor is not None
        answer = await self.executor(
            payload["command"], role=payload["role"], staff_id=payload["staff_id"]
        )
        if answer is not None:  # it is ours: answer the process that asked
            self.publish(
                f"{REPLY}{payload['from']}", {"request": payload["request"], "answer": answer}
            )

    async def _listen(self, pubsub: Any) -> None:
        start = len(self.prefix) + 1
        while True:
            try:
                async for message in pubsub.listen():
                    if message.get("type") != "pmessage":
                        continue
                    channel = message["channel"].decode()[start:]
                    payload = json.loads(message["data"])
                    if channel == RPC:
                        self._request(payload)
                    elif channel == f"{REPLY}{self.process_id}":
                        future = self._replies.pop(payload["request"], None)
                        if future is not None and not future.done():
                            future.set_result(payload["answer"])
                    elif not channel.startswith(REPLY):
                        super().publish(channel, payload)
            except asyncio.CancelledError:
                raise
            except Exception:  # a dropped Redis connection: wait, then listen again
                log.exception("redis hub lost its subscription; retrying")
                await asyncio.sleep(1.0)
                await pubsub.psubscribe(f"{self.prefix}:*")
