"""The lease keeper (issue 12): this process renews the leases of the sessions it runs, and takes
over the coach's sessions whose process has died, next to `live.resume`, which it calls.

A lease this process could not renew was taken over while it stalled (app/sessions/leases.py):
its runner lets go of the session before anything else is done in the round, so that a lapsed
lease this process takes back is resumed afresh from the log, never carried on by the runner
that lost it. Resumes run one after another beside the rounds, their leases renewed meanwhile:
under load one took 3 to 9 s (the learner rebuilt from every instance), and done in the round
it held every renewal of this process that long, so a session just taken lapsed before its
first renewal and was taken back (session 22 changed hands three times in one bench). Run all
at once they were worse: 20 rebuilds at a time starved the process's own sessions, whose leases
lapsed in turn (268 takeovers in one bench). The learner is the engine's, shared by every
session: a round takes up to `TAKES_PER_ROUND` lapsed leases, only when no resume is under way,
and their sessions are resumed after one rebuild for them all (before, one a round, each with a
rebuild of its own: minutes for a process that died with 100). A lease left lapsed is renewed
by its owner if that owner was only slow (a renewal does not look at `expires_at`), so a take
that loses that race takes nothing."""

from __future__ import annotations

import asyncio
import logging

from app.db import writing
from app.kit.clock import sleep_unless
from app.scenarios.c25k import desk, live
from app.sessions import leases, relearn
from app.sessions.engine import Engine

log = logging.getLogger("insitu.leases")
# Lapsed leases one round takes at most. Their sessions share one rebuild of the learner (3-9 s
# on two loaded cores), then each resume is a few reads: a process that died with 100 sessions
# is taken over in 7 rounds and 7 rebuilds, where one a round took 100 rounds and 100 rebuilds
# one after another (minutes for the last person on a treadmill). 20 rebuilds at once, not one,
# were what starved a process into 268 takeovers (docs/performance.md, "Two processes").
TAKES_PER_ROUND = 16


async def keep(engine: Engine, stopping: asyncio.Event) -> None:
    """Renew this process's leases and take over lapsed ones until `stopping` is set.

    It is stopped by the event, between rounds, never cancelled in the middle of one: a
    transaction cut off half way would keep its connection from going back to the pool. It
    returns once the resumes it started have ended."""
    owner = engine.owner
    assert owner is not None
    resuming: dict[int, leases.Lease] = {}
    tasks: set[asyncio.Task[None]] = set()
    try:
        while not stopping.is_set():
            if await sleep_unless(engine.clock, leases.RENEW_S, stopping):
                return
            try:
                won = await keep_once(engine, owner, resuming=resuming)
                if won:
                    resuming.update(won)
                    task = asyncio.create_task(_resume_each(engine, won, resuming))
                    engine.clock.watch(task)
                    tasks.add(task)
                    task.add_done_callback(tasks.discard)
            except asyncio.CancelledError:
                raise
            except Exception:  # the next round tries again; the server must not stop over it
                log.exception("lease keeping failed")
    finally:
        if tasks:
            await asyncio.gather(*tasks, return_exceptions=True)


async def keep_once(
    engine: Engine, owner: str, *, resuming: dict[int, leases.Lease]
) -> list[tuple[int, leases.Lease]]:
    """One round: renew (the sessions being resumed too), let go of what was lost, take what
    lapsed; the leases won, for their sessions to be resumed."""
    now = engine.clock.wall()
    runners = {r.id: r for r in desk.runners(engine) if r.log.lease is not None}
    held = {sid: r.log.lease for sid, r in runners.items() if r.log.lease is not None}
    async with writing(engine.sessionmaker) as db:
        renewed = await leases.renew(db, held={**resuming, **held}, at=now)
        lapsed = await leases.lapsed(db, at=now)
    for sid, runner in runners.items():
        if sid not in renewed:  # taken over (or ended) meanwhile
            runner.lose()
    won: list[tuple[int, leases.Lease]] = []
    if lapsed and not resuming:
        async with writing(engine.sessionmaker) as db:  # one transaction for the round's takes
            for session_id in lapsed[:TAKES_PER_ROUND]:
                lease = await leases.take(db, session_id=session_id, owner=owner, at=now)
                if lease is not None and session_id not in engine.live:
                    won.append((session_id, lease))
    return won


async def _resume_each(
    engine: Engine, won: list[tuple[int, leases.Lease]], resuming: dict[int, leases.Lease]
) -> None:
    """The round's sessions resumed one after another, after one rebuild of the shared learner
    for all of them (their takes committed: it holds every instance their old owner stored)."""
    try:
        await relearn.rebuild_learner(engine)
    except Exception:  # their leases, no longer renewed, lapse and are taken again
        log.exception("the learner could not be rebuilt for %d sessions", len(won))
        for session_id, _ in won:
            resuming.pop(session_id, None)
        return
    for session_id, lease in won:
        try:
            await live.resume(engine, session_id=session_id, lease=lease, rebuilt=True)
        except Exception:  # its lease, no longer renewed, lapses and is taken again
            log.exception("session %s could not be resumed", session_id)
            continue
        finally:
            resuming.pop(session_id, None)
        engine.takeovers += 1
        log.warning("took over session %s", session_id)
