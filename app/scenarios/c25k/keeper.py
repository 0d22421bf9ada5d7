"""The lease keeper (issue 12): this process renews the leases of the sessions it runs, and takes
over the coach's sessions whose process has died, next to `live.resume`, which it calls.

A lease this process could not renew was taken over while it stalled (app/sessions/leases.py):
its runner lets go of the session before anything else is done in the round, so that a lapsed
lease this process takes back is resumed afresh from the log, never carried on by the runner
that lost it."""

from __future__ import annotations

import asyncio
import logging

from app.db import writing
from app.kit.clock import sleep_unless
from app.scenarios.c25k import desk, live
from app.sessions import leases
from app.sessions.engine import Engine

log = logging.getLogger("insitu.leases")


async def keep(engine: Engine, stopping: asyncio.Event) -> None:
    """Renew this process's leases and take over lapsed ones until `stopping` is set.

    It is stopped by the event, between rounds, never cancelled in the middle of one: a
    transaction cut off half way would keep its connection from going back to the pool."""
    owner = engine.owner
    assert owner is not None
    while not stopping.is_set():
        if await sleep_unless(engine.clock, leases.RENEW_S, stopping):
            return
        try:
            await keep_once(engine, owner)
        except asyncio.CancelledError:
            raise
        except Exception:  # the next round tries again; the server must not stop over it
            log.exception("lease keeping failed")


async def keep_once(engine: Engine, owner: str) -> None:
    """One round: renew, let go of what was lost, take over what lapsed."""
    now = engine.clock.wall()
    runners = {r.id: r for r in desk.runners(engine) if r.log.lease is not None}
    async with writing(engine.sessionmaker) as db:
        held = {sid: r.log.lease for sid, r in runners.items() if r.log.lease is not None}
        renewed = await leases.renew(db, held=held, at=now)
        lapsed = await leases.lapsed(db, at=now)
    for sid, runner in runners.items():
        if sid not in renewed:  # taken over (or ended) meanwhile
            runner.lose()
    for session_id in lapsed:
        async with writing(engine.sessionmaker) as db:
            won = await leases.take(db, session_id=session_id, owner=owner, at=now)
        if won is not None and session_id not in engine.live:
            await live.resume(engine, session_id=session_id, lease=won)
            engine.takeovers += 1
            log.warning("took over session %s", session_id)
