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
from typing import Any

import redis.asyncio as redis

from app.realtime.hub import Hub

log = logging.getLogger("insitu.realtime")


class RedisHub(Hub):
    def __init__(self, url: str, *, prefix: str = "insitu") -> None:
        super().__init__()
        self.url = url
        self.prefix = prefix
        self._client: redis.Redis | None = None
        self._outbox: asyncio.Queue[tuple[str, str]] = asyncio.Queue()
        self._tasks: list[asyncio.Task[None]] = []
        self._ready = asyncio.Event()

    async def start(self) -> None:
        self._client = redis.from_url(self.url)
        pubsub = self._client.pubsub()
        await pubsub.psubscribe(f"{self.prefix}:*")
        self._tasks = [
            asyncio.create_task(self._listen(pubsub), name="redis-hub-listen"),
            asyncio.create_task(self._send(), name="redis-hub-send"),
        ]
        self._ready.set()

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

    async def _listen(self, pubsub: Any) -> None:
        start = len(self.prefix) + 1
        while True:
            try:
                async for message in pubsub.listen():
                    if message.get("type") != "pmessage":
                        continue
                    channel = message["channel"].decode()[start:]
                    super().publish(channel, json.loads(message["data"]))
            except asyncio.CancelledError:
                raise
            except Exception:  # a dropped Redis connection: wait, then listen again
                log.exception("redis hub lost its subscription; retrying")
                await asyncio.sleep(1.0)
                await pubsub.psubscribe(f"{self.prefix}:*")
