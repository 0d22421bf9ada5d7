"""The figures of paper 000's analysis (Section III.C) from the log, aggregated in SQL.

- Action distributions (Figs. 4 and 5): executed social-support actions, `{action type}/{style}`,
  counted per condition or per participant, normalised per group.
- Learning curves: per C25K session, in order, the learner's suggestions per minute, the
  expert's accepts, refusals, "not now"s and timeouts (passive acceptance), and the thresholds
  when the session ended.
Runs and walks are left out of both: their timing is the programme's, not anyone's choice.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy import func, select
from sqlalchemy.ext.asyncio import AsyncSession

from app.kit.statistics import distribution
from app.participants.models import Participant
from app.research import stamps
from app.sessions.kinds import Scenario
from app.sessions.models import Session, SessionEvent

TASKS = ("run", "walk")


async def action_counts(
    db: AsyncSession, *, by: str, participant: str | None = None, condition: str | None = None
) -> dict[str, dict[str, int]]:
    """Executed social-support actions per group (`condition` or `participant`)."""
    kind = SessionEvent.payload["action_type"].as_string()
    style = SessionEvent.payload["style"].as_string()
    group = Session.condition if by == "condition" else Participant.code
    query = (
        select(group, kind, style, func.count())
        .join(Session, Session.id == SessionEvent.session_id)
        .join(Participant, Participant.id == Session.participant_id)
        .where(
            SessionEvent.type == "action_executed",
            Session.scenario == Scenario.C25K.value,
            kind.not_in(TASKS),
        )
        .group_by(group, kind, style)
    )
    if participant is not None:
        query = query.where(Participant.code == participant)
    if condition is not None:
        query = query.where(Session.condition == condition)
    counts: dict[str, dict[str, int]] = {}
    for name, action_type, action_style, n in await db.execute(query):
        counts.setdefault(str(name), {})[f"{action_type}/{action_style}"] = int(n)
    return counts


async def distributions(db: AsyncSession, *, by: str) -> dict[str, Any]:
    return shape(await action_counts(db, by=by), by=by)


def shape(counts: dict[str, dict[str, int]], *, by: str) -> dict[str, Any]:
    """Figs. 4 and 5 from the counts per group: every group over the same labels, normalised
    (app.research.imports gives the same from another server's events export)."""
    labels = sorted({label for group in counts.values() for label in group})
    return {
        "by": by,
        "labels": labels,
        "groups": {
            name: {"counts": c, "distribution": distribution(c, labels), "total": sum(c.values())}
            for name, c in sorted(counts.items())
        },
    }


async def curves(db: AsyncSession, *, participant: str | None = None) -> list[dict[str, Any]]:
    """One row per C25K session, in order: the learning curve's points."""
    outcome = SessionEvent.payload["outcome"].as_string()
    origin = SessionEvent.payload["origin"].as_string()
    kind = SessionEvent.payload["action_type"].as_string()
    sessions_q = (
        select(Session.id, Participant.code, Session.condition, Session.started_at, Session.summary)
        .join(Participant, Participant.id == Session.participant_id)
        .where(Session.scenario == Scenario.C25K.value)
        .order_by(Session.id)
    )
    if participant is not None:
        sessions_q = sessions_q.where(Participant.code == participant)
    rows = (await db.execute(sessions_q)).all()
    ids = [r[0] for r in rows]
    tallies: dict[int, dict[str, int]] = {}
    if ids:
        counted = await db.execute(
            select(SessionEvent.session_id, origin, outcome, func.count())
            .where(
                SessionEvent.type == "decision",
                SessionEvent.session_id.in_(ids),
                kind.not_in(TASKS),
            )
            .group_by(SessionEvent.session_id, origin, outcome)
        )
        for sid, who, what, n in counted:
            key = "initiated" if what == "initiated" else f"{who}:{what}"
            tallies.setdefault(sid, {})[key] = tallies.get(sid, {}).get(key, 0) + int(n)
    points = []
    offset = stamps.with_offset(db)
    for index, (sid, code, condition, started_at, summary) in enumerate(rows, start=1):
        t = tallies.get(sid, {})
        minutes = float((summary or {}).get("elapsed_s", 0.0)) / 60
        accepted = t.get("learner:accepted", 0)
        refused = t.get("learner:refused", 0)
        not_now = t.get("learner:not_now", 0)
        timeouts = t.get("learner:passive_accepted", 0)
        suggestions = accepted + refused + not_now + timeouts
        thresholds = (summary or {}).get("threshold", {})
        points.append(
            {
                "session": index,
                "session_id": sid,
                "participant_code": code,
                "condition": condition,
                "started_at": None
                if started_at is None
                else stamps.as_written(started_at, offset=offset).isoformat(),
                "minutes": round(minutes, 2),
                "suggestions": suggestions,
                "suggestions_per_minute": round(suggestions / minutes, 4) if minutes else None,
                "accepted": accepted,
                "refused": refused,
                "not_now": not_now,
                "timeouts": timeouts,
                "initiated": t.get("initiated", 0),
                "autonomous": t.get("learner:autonomous", 0),
                "acceptance": round(accepted / suggestions, 4) if suggestions else None,
                "threshold_style": thresholds.get("style"),
                "threshold_action_type": thresholds.get("action_type"),
            }
        )
    return points


async def tutor_outcomes(db: AsyncSession) -> list[dict[str, Any]]:
    """Per finished nonogram session (paper 001, Section 4.2): solving time before and after the
    interaction, their difference, and what Exp3 ended on."""
    rows = await db.execute(
        select(Session.id, Participant.code, Session.condition, Session.status, Session.summary)
        .join(Participant, Participant.id == Session.participant_id)
        .where(Session.scenario == Scenario.NONOGRAM.value)
        .order_by(Session.id)
    )
    outcomes = []
    for sid, code, condition, status, summary in rows:
        s = summary or {}
        interaction = [p["seconds"] for p in s.get("puzzles", []) if p["phase"] == "interaction"]
        outcomes.append(
            {
                "session_id": sid,
                "participant_code": code,
                "condition": condition,
                "status": status,
                "pre_s": s.get("pre_s"),
                "post_s": s.get("post_s"),
                "improvement_s": s.get("improvement_s"),
                "interaction_puzzles": len(interaction),
                "interaction_s": round(sum(interaction), 3) if interaction else None,
                "policy": s.get("policy", "exp3"),  # sessions before issue 25 ran Exp3
                "exp3_rounds": s.get("rounds"),
                "probabilities": s.get("probabilities"),
            }
        )
    return outcomes
