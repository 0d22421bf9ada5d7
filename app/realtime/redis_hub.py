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
import time
import uuid
from collections import OrderedDict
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
# A claimed command is withdrawn, not answered, by a process that lost the session meanwhile (it
# stalled past its lease and another process took the session over: the command's write was
# refused, so it was not applied). The asker asks again until the new owner claims it; each
# process runs a request once however often it is asked (`_taken`, the last `TAKEN` requests).
TAKEN = 4096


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
        # Per relayed request: the claims, withdrawals and answer that come back for it.
        self._replies: dict[str, asyncio.Queue[dict[str, Any]]] = {}
        self._taken: OrderedDict[str, None] = OrderedDict()  # requests this process ran
        self._moved: dict[int, float] = {}  # sessions lost here to a takeover: since when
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

    def moved(self, session_id: int) -> None:
        """This process lost the session to a takeover: a command for it is relayed to the
        new owner, which may still be resuming it, so the asker waits for its claim longer."""
        now = time.monotonic()
        self._moved = {s: at for s, at in self._moved.items() if now - at < ANSWER_S}
        self._moved[session_id] = now

    async def relay(
        self, command: dict[str, Any], *, role: str | None, staff_id: int | None
    ) -> dict[str, Any]:
        """Ask the other processes to run a session command: the one that runs the session
        claims it and answers when it is done, with its real outcome. No claim in `CLAIM_S`
        means no process runs it. A process that claimed it and then lost the session to a
        takeover withdraws its claim (it did not apply the command), and the command is asked
        again, for the new owner, until `ANSWER_S` has passed."""
        request = uuid.uuid4().hex
        replies: asyncio.Queue[dict[str, Any]] = asyncio.Queue()
        self._replies[request] = replies
        ask = {
            "request": request,
            "from": self.process_id,
            "command": command,
            "role": role,
            "staff_id": staff_id,
        }
        session = command.get("session_id")
        started = time.monotonic()
        ends = started + ANSWER_S
        moving = isinstance(session, int) and session in self._moved
        claims: set[str] = set()  # the processes that claimed it and have not withdrawn
        asked = started
        self.publish(RPC, ask)
        try:
            while True:
                now = time.monotonic()
                wait = ends - now if claims else min(asked + CLAIM_S, ends) - now
                try:
                    reply = await asyncio.wait_for(replies.get(), max(wait, 0.0))
                except TimeoutError:
                    if claims:
                        return _error(
                            "timeout",
                            f"the process running session {session} did not answer within"
                            f" {ANSWER_S:g} s: whether the command was applied is unknown",
                        )
                    if not moving or time.monotonic() >= ends:
                        return _error("not_found", f"no live session {session} anywhere")
                    asked = time.monotonic()  # the new owner is still resuming it: again
                    self.publish(RPC, ask)
                    continue
                if "answer" in reply:
                    return dict(reply["answer"])
                if reply.get("withdrawn"):
                    claims.discard(reply["by"])
                    if not claims:  # nobody has it now: ask whoever took the session over
                        moving, asked = True, time.monotonic()
                        self.publish(RPC, ask)
                else:
                    claims.add(reply["by"])
        finally:
            self._replies.pop(request, None)

    def _request(self, payload: dict[str, Any]) -> None:
        if payload.get("from") == self.process_id or self.executor is None:
            return
        if not self.live_here(payload["command"].get("session_id")):
            return  # another process's, or nobody's: the asker hears nothing from here
        if payload["request"] in self._taken:
            return  # asked again after a withdrawal: it is running here already
        self._taken[payload["request"]] = None
        while len(self._taken) > TAKEN:
            self._taken.popitem(last=False)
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
        request = payload["request"]
        if _code(answer) == "not_found" and not self.live_here(payload["command"]["session_id"]):
            # Lost here while it ran (taken over: its write was refused) or ended: not applied
            # here; whoever runs the session now answers it, or nobody does (`not_found`).
            self._reply(payload, {"request": request, "withdrawn": True})
            return
        self._reply(payload, {"request": request, "answer": answer})

    def _reply(self, payload: dict[str, Any], message: dict[str, Any]) -> None:
        self.publish(f"{REPLY}{payload['from']}", {**message, "by": self.process_id})

    def _replied(self, payload: dict[str, Any]) -> None:
        """A claim, a withdrawal or an answer; the first answer is the one (two claims at a
        takeover's hand-over still give the client one answer)."""
        waiting = self._replies.get(payload["request"])
        if waiting is not None:  # else answered already, or given up on
            waiting.put_nowait(payload)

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


def _code(answer: dict[str, Any]) -> str | None:
    return answer.get("error", {}).get("code") if answer.get("type") == "error" else None


def _error(code: str, message: str) -> dict[str, Any]:
    return {"type": "error", "error": {"code": code, "message": message}}
