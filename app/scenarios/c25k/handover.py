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
        if await _hand_over(runner):
            handed.append(runner.id)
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
        payload = state(runner)
        async with writing(engine.sessionmaker) as db:
            runner.log.seq += 1
            await service.append(
                db,
                session_id=runner.id,
                seq=runner.log.seq,
                at=at,
                type=HANDED_OVER,
                payload=payload,
            )
            await leases.let_go(db, session_id=runner.id, owner=engine.owner, at=at)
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


def state(runner: SessionRunner) -> dict[str, Any]:
    """What the next owner needs beyond the log, with times as seconds of elapsed time."""
    base = runner.started_at
    m = runner.moderator

    def since(t: float | None) -> float | None:
        return None if t is None else t - base

    pending = m.pending
    return {
        "owner": runner.engine.owner,
        "elapsed_s": runner.elapsed,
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
        "last_action_s": since(runner.last_action_at),
        "speaking_until_s": since(runner.speaking_until) if runner.speaking_until else None,
        "pre": runner.pre,
        "robot_online": runner.robot_online,
        "stats": {
            "suggestions": runner.stats.suggestions,
            "outcomes": dict(runner.stats.outcomes),
            "executed": runner.stats.executed,
            "robot_errors": runner.stats.robot_errors,
            "instances": runner.stats.instances,
        },
    }


def restore(runner: SessionRunner, handed: dict[str, Any]) -> None:
    """Put a handed-over session's state back on the runner that resumes it."""
    base = runner.started_at

    def at(seconds: float | None) -> float | None:
        return None if seconds is None else base + seconds

    m = runner.moderator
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
    runner.last_action_at = at(handed["last_action_s"])
    runner.speaking_until = at(handed["speaking_until_s"]) or 0.0
    runner.pre = handed["pre"]
    runner.robot_online = handed["robot_online"]
    s = handed["stats"]
    runner.stats.suggestions = s["suggestions"]
    runner.stats.outcomes = dict(s["outcomes"])
    runner.stats.executed = s["executed"]
    runner.stats.robot_errors = s["robot_errors"]
    runner.stats.instances = s["instances"]
