"""Rolling restarts lose nothing (issue 18): a process told to stop hands its sessions over.

With several processes (Redis), SIGTERM no longer ends this process's live sessions. Each one's
loop stops after the tick it is in; what the log alone cannot give back (the pending suggestion,
the moderator's queue, rate limit and ids, the mode, the last action, PRE, the counts of the
summary) is written as the session's last event, `session_handed_over`, in the transaction that
lets go of its lease. The lease is left already lapsed, so another process's keeper takes it at
its next round (`leases.RENEW_S`, 1 s), not after `LEASE_S`, and `live.resume` restores this
state before the first tick. Times are kept as seconds of the session's elapsed time, the one
clock both processes agree on (each process's monotonic clock is its own).
"""

from __future__ import annotations

import itertools
import logging
from typing import Any

from app.db import writing
from app.moderation.moderator import Candidate, Origin, Pending
from app.scenarios.c25k import desk
from app.scenarios.c25k.coaching import Coaching
from app.scenarios.c25k.runner import SessionRunner
from app.scenarios.c25k.state import C25K_SCHEMA
from app.sessions import leases, service
from app.sessions.engine import Engine
from app.sessions.log import channel, wire

HANDED_OVER = "session_handed_over"
log = logging.getLogger("insitu.handover")


async def hand_over(engine: Engine) -> list[int]:
    """Stop every live session here and leave it to another process; the ids handed over."""
    assert engine.owner is not None, "only processes that hold leases hand sessions over"
    engine.draining = True
    handed = []
    for runner in desk.runners(engine):
        try:
            if await _hand_over(runner):
                handed.append(runner.id)
        except leases.LeaseLost:  # taken over while this process stalled: not ours to hand on
            log.warning("session %s was taken over before it could be handed over", runner.id)
    if handed:
        log.warning("handed %d sessions over: %s", len(handed), handed)
    return handed


async def _hand_over(runner: SessionRunner) -> bool:
    engine = runner.engine
    assert engine.owner is not None
    async with runner.lock:
        if runner.done.is_set():
            return False
        runner.done.set()  # the loop ends at its next wake; commands here are refused
        at = engine.clock.wall()
        await runner.log.flush(at=at, feature_schema_version=C25K_SCHEMA.version)
        payload = state(runner.coach, owner=engine.owner, now=engine.clock.now())
        async with writing(engine.sessionmaker) as db:
            # The fence first: appended before it, the event was flushed by the fence's query
            # and met the new owner's seq (UniqueViolation, the shutdown failed) before the
            # lease could say `LeaseLost` (tests/sessions/test_takeover_many.py, PostgreSQL).
            assert runner.log.lease is not None
            await leases.let_go(db, session_id=runner.id, lease=runner.log.lease, at=at)
            seq = runner.log.seq + 1  # counted once committed, as a session's end is
            await service.append(
                db,
                session_id=runner.id,
                seq=seq,
                at=at,
                type=HANDED_OVER,
                payload=payload,
            )
        runner.log.seq = seq
        engine.live.pop(runner.id, None)
        engine.hub.publish(
            channel(runner.id),
            wire(
                session_id=runner.id, seq=runner.log.seq, at=at, type=HANDED_OVER, payload=payload
            ),
        )
    if runner.task is not None:
        runner.task.cancel()
    return True


def _candidate(c: Candidate) -> dict[str, Any]:
    return {
        "action_type": c.action_type,
        "style": c.style,
        "action": c.action,
        "origin": c.origin.value,
        "state": list(c.state),
        "why": c.why,
        "segment": c.segment,
        "words": c.words,
    }


def _from(data: dict[str, Any]) -> Candidate:
    return Candidate(
        data["action_type"],
        data["style"],
        data["action"],
        Origin(data["origin"]),
        tuple(data["state"]),
        data["why"],
        data["segment"],
        data.get("words"),  # absent in a handover from before issue 23
    )


def state(run: Coaching, *, owner: str, now: float) -> dict[str, Any]:
    """What the next owner needs beyond the log, with times as seconds of elapsed time."""
    base = run.started_at
    m = run.moderator

    def since(t: float | None) -> float | None:
        return None if t is None else t - base

    pending = m.pending
    return {
        "owner": owner,
        "elapsed_s": run.elapsed(now),
        "pending": None
        if pending is None
        else {
            "id": pending.id,
            "candidate": _candidate(pending.candidate),
            "created_s": since(pending.created_at),
            "expires_s": since(pending.expires_at),
        },
        # Learner candidates go stale in 2 s (CANDIDATE_TTL_S); runs and walks wait their turn.
        "queued": [
            {"candidate": _candidate(c), "offered_s": since(offered)}
            for _, _, offered, c in sorted(m._queue)
            if c.origin is Origin.PROGRAMME
        ],
        "autonomous": m.autonomous,
        "last_suggested_s": since(m.last_suggested_at),
        "next_id": next(m._ids),
        "resolved": dict(m._resolved),
        "last_action_s": since(run.last_action_at),
        "speaking_until_s": since(run.speaking_until) if run.speaking_until else None,
        "pre": run.pre,
        "robot_online": run.robot_online,
        "stats": {
            "suggestions": run.stats.suggestions,
            "outcomes": dict(run.stats.outcomes),
            "executed": run.stats.executed,
            "robot_errors": run.stats.robot_errors,
            "instances": run.stats.instances,
        },
    }


def restore(run: Coaching, handed: dict[str, Any]) -> None:
    """Put a handed-over session's state back on the run that resumes it."""
    base = run.started_at

    def at(seconds: float | None) -> float | None:
        return None if seconds is None else base + seconds

    m = run.moderator
    if handed["pending"] is not None:
        p = handed["pending"]
        m.pending = Pending(
            p["id"], _from(p["candidate"]), base + p["created_s"], base + p["expires_s"]
        )
    for q in handed["queued"]:
        m.offer(_from(q["candidate"]), base + q["offered_s"])
    m.autonomous = handed["autonomous"]
    m.last_suggested_at = at(handed["last_suggested_s"])
    m._ids = itertools.count(handed["next_id"])
    m._resolved = dict(handed["resolved"])
    run.last_action_at = at(handed["last_action_s"])
    run.speaking_until = at(handed["speaking_until_s"]) or 0.0
    run.pre = handed["pre"]
    run.robot_online = handed["robot_online"]
    s = handed["stats"]
    run.stats.suggestions = s["suggestions"]
    run.stats.outcomes = dict(s["outcomes"])
    run.stats.executed = s["executed"]
    run.stats.robot_errors = s["robot_errors"]
    run.stats.instances = s["instances"]
