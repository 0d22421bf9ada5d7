"""The lease keeper (issue 12): this process renews the leases of the sessions it runs, and takes
over the coach's sessions whose process has died, next to `live.resume`, which it calls."""

from __future__ import annotations

import asyncio
import logging

from app.db import writing
from app.kit.clock import sleep_unless
from app.scenarios.c25k import live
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
            now = engine.clock.wall()
            async with writing(engine.sessionmaker) as db:
                await leases.renew(db, owner=owner, session_ids=list(engine.live), at=now)
                lapsed = await leases.lapsed(db, at=now)
            for session_id in lapsed:
                async with writing(engine.sessionmaker) as db:
                    won = await leases.take(db, session_id=session_id, owner=owner, at=now)
                if won and session_id not in engine.live:
                    await live.resume(engine, session_id=session_id)
                    engine.takeovers += 1
                    log.warning("took over session %s", session_id)
        except asyncio.CancelledError:
            raise
        except Exception:  # the next round tries again; the server must not stop over it
            log.exception("lease keeping failed")
