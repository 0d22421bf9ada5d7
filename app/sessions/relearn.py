"""Rebuilding the engine's learner from storage without stopping anyone (issue 22).

The learner is shared by every live session, so a rebuild (an undo that cannot be done in
place, a takeover) must neither hold a session's lock nor block the 2 Hz loop. The stored
instances are read as one piece of the shared group commit: everything a session learned before
the read is already queued ahead of it (a tick learns and queues its commit in one step, with no
await between), so it is in what the read returns; everything learned after is in the old
learner's journal. The new learner is built in a worker thread, told the journal, and swapped in
with no await between the two, so no answer is lost to the swap.

Several processes (issue 18): each one's sessions teach its own learner at once; what the others
commit reaches it by `follow`, which looks for instances newer than it has seen from sessions
not live here, every tick, and then rebuilds: the learner every process ends with is the one
storage gives, in storage's order, threshold included (docs/architecture.md), not an order of
arrival.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Awaitable, Callable

from sqlalchemy import func, select, update
from sqlalchemy.ext.asyncio import AsyncConnection

from app.db import group_commit
from app.kit.clock import sleep_unless
from app.learning import service as learning
from app.learning.dual import DualLearner, StoredInstance
from app.learning.models import TrainingInstance
from app.learning.rewards import QUIET
from app.sessions.engine import Engine

log = logging.getLogger("insitu.learning")
MAX_ROUNDS = 5  # a rebuild is redone while undos keep landing during it; this bounds the loop


async def rebuild_learner(engine: Engine) -> DualLearner:
    """Swap in the learner every stored instance not undone makes; the one now in use.

    Rebuilds asked for while one runs are served by the next one together.
    """
    engine.rebuilds_asked += 1
    ticket = engine.rebuilds_asked
    async with engine.rebuilding:
        if engine.rebuilds_served >= ticket:
            return engine.learner
        covered = engine.rebuilds_asked
        for _ in range(MAX_ROUNDS):
            old = engine.learner
            journal = old.journal = []
            try:
                instances = await group_commit(engine.database).run(_loader(old.schema.version))
                new = await asyncio.to_thread(
                    DualLearner.rebuild,
                    old.space,
                    old.schema,
                    instances,
                    classifier=old.classifier,
                )
            finally:
                old.journal = None
            exact = new.replay(journal)
            engine.learner = new  # no await since the replay: nothing was learned in between
            if exact:
                break
        else:
            log.warning("the learner was rebuilt %d times while undos kept arriving", MAX_ROUNDS)
        engine.rebuilds_served = covered
        return engine.learner


async def revoke_newest(engine: Engine, *, session_id: int) -> int:
    """Mark the instances of the session's newest trained decision undone; how many.

    Through the group commit like every other write: on SQLite a second writer beside it
    would wait on (or, after its read, be refused) the single write lock.
    """

    async def revoke(connection: AsyncConnection) -> int:
        newest = await connection.scalar(
            select(func.max(TrainingInstance.event_id)).where(
                TrainingInstance.session_id == session_id,
                TrainingInstance.revoked.is_(False),
                # a sampled quiet tick is no decision of the instructor's: never the one undone
                TrainingInstance.label != QUIET,
            )
        )
        if newest is None:
            return 0
        result = await connection.execute(
            update(TrainingInstance)
            .where(TrainingInstance.event_id == newest, TrainingInstance.revoked.is_(False))
            .values(revoked=True)
        )
        return int(result.rowcount or 0)

    count: int = await group_commit(engine.database).run(revoke)
    return count


async def follow_once(engine: Engine) -> bool:
    """Rebuild the learner if another process stored instances since the last look; whether."""
    seen, here = engine.instances_seen, list(engine.live)

    async def foreign(connection: AsyncConnection) -> int | None:
        found: int | None = await connection.scalar(
            select(func.max(TrainingInstance.id)).where(
                TrainingInstance.id > seen,
                # a session run here taught this learner as it went; None: an import
                TrainingInstance.session_id.is_(None) | TrainingInstance.session_id.not_in(here),
            )
        )
        return found

    newest = await group_commit(engine.database).run(foreign)
    if newest is None:
        return False
    await rebuild_learner(engine)  # reads after this look: everything up to `newest` is in it
    engine.instances_seen = max(engine.instances_seen, newest)
    return True


async def follow(engine: Engine, stopping: asyncio.Event) -> None:
    """`follow_once` every tick until `stopping` is set: a decision waits at most one tick."""
    while not stopping.is_set():
        if await sleep_unless(engine.clock, engine.settings.tick_s, stopping):
            return
        try:
            await follow_once(engine)
        except asyncio.CancelledError:
            raise
        except Exception:  # the next tick tries again
            log.exception("following the other processes' instances failed")


def _loader(version: int) -> Callable[[AsyncConnection], Awaitable[list[StoredInstance]]]:
    async def load(connection: AsyncConnection) -> list[StoredInstance]:
        rows = await connection.execute(learning.standing_instances(version))
        return [StoredInstance(*row) for row in rows]

    return load
