"""A relayed command answers once with its real outcome across a takeover (issue 31, row 6).

Three hubs on one Redis: the asker, the old owner (which claims the command, then loses the
session while running it: its write refused, the command not applied) and the new owner. On
66fa056 the old owner's `not_found` was the answer, though the session ran on; now the old
owner withdraws its claim and the command is asked again until the new owner claims it."""

from __future__ import annotations

import asyncio
import time
import uuid
from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager
from typing import Any

from app.realtime import redis_hub
from app.realtime.redis_hub import RedisHub
from tests.test_redis_hub import REDIS, redis_or_skip

SESSION = 7
NOT_HERE = {"type": "error", "error": {"code": "not_found", "message": "taken over"}}


@asynccontextmanager
async def hubs(n: int) -> AsyncIterator[list[RedisHub]]:
    await redis_or_skip()
    prefix = f"insitu-test-{uuid.uuid4().hex[:8]}"
    made = [RedisHub(REDIS, prefix=prefix) for _ in range(n)]
    for hub in made:
        await hub.start()
    try:
        yield made
    finally:
        for hub in made:
            await hub.stop()


def owner(
    hub: RedisHub,
    *,
    live: Callable[[], bool],
    run: Callable[[dict[str, Any]], Awaitable[dict[str, Any]]],
) -> list[dict[str, Any]]:
    """Make `hub` a process that runs SESSION while `live()`; the commands it ran."""
    ran: list[dict[str, Any]] = []

    async def execute(command: dict[str, Any], **_: Any) -> dict[str, Any]:
        ran.append(command)
        return await run(command)

    hub.executor = execute
    hub.runs = lambda sid: sid == SESSION and live()
    return ran


async def test_a_claim_withdrawn_by_an_owner_that_lost_the_session_goes_to_the_new_owner() -> None:
    async with hubs(3) as (asker, old, new):
        state = {"old": True, "new": False}

        async def lose_it(command: dict[str, Any]) -> dict[str, Any]:
            await asyncio.sleep(0.3)  # its write waits, then is refused: taken over
            state["old"], state["new"] = False, False  # the new owner is still resuming
            asyncio.get_running_loop().call_later(0.5, state.update, {"new": True})
            return NOT_HERE

        async def apply(command: dict[str, Any]) -> dict[str, Any]:
            return {"type": "result", "success": True, "result": {"by": "new"}}

        ran_old = owner(old, live=lambda: state["old"], run=lose_it)
        ran_new = owner(new, live=lambda: state["new"], run=apply)
        asked = time.monotonic()
        answer = await asker.relay(
            {"type": "session.stop", "session_id": SESSION}, role="instructor", staff_id=1
        )
        took = time.monotonic() - asked
        await asyncio.sleep(0.3)  # time for a second run anywhere to show
    assert answer == {"type": "result", "success": True, "result": {"by": "new"}}
    assert len(ran_old) == 1 and len(ran_new) == 1  # run once on each, applied once
    # withdrawn at 0.3 s; the new owner live at 0.8 s, and claims at the next ask (every CLAIM_S)
    assert 0.8 < took < 0.3 + redis_hub.CLAIM_S + 1.0


async def test_a_request_asked_again_runs_once_where_it_already_runs() -> None:
    """The asker asks again when every claim it had was withdrawn; a claim from the new owner
    may still be on its way then, so the new owner may hear the request twice."""
    async with hubs(2) as (asker, new):

        async def apply(command: dict[str, Any]) -> dict[str, Any]:
            await asyncio.sleep(0.2)
            return {"type": "result", "success": True, "result": None}

        ran = owner(new, live=lambda: True, run=apply)
        replies: asyncio.Queue[dict[str, Any]] = asyncio.Queue()
        asker._replies["r1"] = replies
        ask = {
            "request": "r1",
            "from": asker.process_id,
            "command": {"type": "session.stop", "session_id": SESSION},
            "role": None,
            "staff_id": None,
        }
        asker.publish(redis_hub.RPC, ask)
        asker.publish(redis_hub.RPC, ask)  # asked again at once
        heard = [await asyncio.wait_for(replies.get(), 2) for _ in range(2)]
        await asyncio.sleep(0.5)  # time for a second claim or answer to arrive
    assert replies.empty()
    assert [("claimed" in h, "answer" in h) for h in heard] == [(True, False), (False, True)]
    assert len(ran) == 1
