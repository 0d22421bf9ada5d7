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
REPLY = "reply:"  # claims and answers, to the process that asked (reply:<process id>)
# The process that runs the session claims a relayed command as it arrives, before running it;
# no claim within 2 s means no process runs the session. A claim is one Redis round trip
# (under 10 ms at 200 sessions on two processes); the wait is 2 s so a loaded process still
# claims in time.
CLAIM_S = 2.0
# A claimed command is answered when it is done, however long that takes: a stop at the end of
# 200 sessions on two processes took more than the 2 s the asker used to wait, and its answer,
# arriving late, was dropped for a `not_found` (issue 31, row 6). 20 s bounds the wait for an
# owner that died mid-command (its sessions are taken over within 15 s), under the bench
# client's 30 s.
ANSWER_S = 20.0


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
        # Per relayed request: its claim and its answer.
        self._replies: dict[str, tuple[asyncio.Future[None], asyncio.Future[dict[str, Any]]]] = {}
        # Runs a relayed command here: set by the app (the websocket registry, bound to it);
        # and whether a session is live here (every scenario's desks), to claim its commands.
        self.executor: Callable[..., Awaitable[dict[str, Any]]] | None = None
        self.runs: Callable[[int], bool] | None = None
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

    def live_here(self, session_id: Any) -> bool:
        """Whether this process runs the session (then it answers for it, and relays nothing)."""
        return isinstance(session_id, int) and self.runs is not None and self.runs(session_id)

    async def relay(
        self, command: dict[str, Any], *, role: str | None, staff_id: int | None
    ) -> dict[str, Any]:
        """Ask the other processes to run a session command: the one that runs the session
        claims it and answers when it is done, with its real outcome. No claim in `CLAIM_S`
        means no process runs it."""
        request = uuid.uuid4().hex
        loop = asyncio.get_running_loop()
        claimed: asyncio.Future[None] = loop.create_future()
        answered: asyncio.Future[dict[str, Any]] = loop.create_future()
        self._replies[request] = (claimed, answered)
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
        session = command.get("session_id")
        try:
            first: set[asyncio.Future[Any]] = {claimed, answered}
            done, _ = await asyncio.wait(first, timeout=CLAIM_S)
            if not done:
                return _error("not_found", f"no live session {session} anywhere")
            try:
                return await asyncio.wait_for(answered, ANSWER_S)
            except TimeoutError:
                return _error(
                    "timeout",
                    f"the process running session {session} did not answer within"
                    f" {ANSWER_S:g} s: whether the command was applied is unknown",
                )
        finally:
            self._replies.pop(request, None)
            claimed.cancel()
            answered.cancel()

    def _request(self, payload: dict[str, Any]) -> None:
        if payload.get("from") == self.process_id or self.executor is None:
            return
        if not self.live_here(payload["command"].get("session_id")):
            return  # another process's, or nobody's: the asker hears nothing from here
        self._reply(payload, {"request": payload["request"], "claimed": True})
        task = asyncio.create_task(self._serve(payload))
        self._serving.add(task)
        task.add_done_callback(self._serving.discard)

    async def _serve(self, payload: dict[str, Any]) -> None:
        assert self.executor is not None
        try:
            answer = await self.executor(
                payload["command"], role=payload["role"], staff_id=payload["staff_id"]
            )
        except Exception:  # claimed, so answered: a bug costs this answer, never the wait
            log.exception("a relayed command failed")
            answer = _error("internal_error", "the server could not do this")
        self._reply(payload, {"request": payload["request"], "answer": answer})

    def _reply(self, payload: dict[str, Any], message: dict[str, Any]) -> None:
        self.publish(f"{REPLY}{payload['from']}", message)

    def _replied(self, payload: dict[str, Any]) -> None:
        """A claim or an answer from the process that runs the session; the first answer is the
        one (two claims at a takeover's hand-over still give the client one answer)."""
        waiting = self._replies.get(payload["request"])
        if waiting is None:
            return  # answered already, or given up on
        claimed, answered = waiting
        if "answer" in payload:
            if not answered.done():
                answered.set_result(payload["answer"])
        elif not claimed.done():
            claimed.set_result(None)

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
                        self._replied(payload)
                    elif not channel.startswith(REPLY):
                        super().publish(channel, payload)
            except asyncio.CancelledError:
                raise
            except Exception:  # a dropped Redis connection: wait, then listen again
                log.exception("redis hub lost its subscription; retrying")
                await asyncio.sleep(1.0)
                await pubsub.psubscribe(f"{self.prefix}:*")


def _error(code: str, message: str) -> dict[str, Any]:
    return {"type": "error", "error": {"code": code, "message": message}}
