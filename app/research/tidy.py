"""Tidy datasets: one row per thing a researcher counts, one named column per variable.

- `states`: one row per 2 Hz tick of a C25K session, each Table III feature its own column, with
  heart rate in bpm, speed in km/h, the programme segment and the mode.
- `decisions`: one row per decision (an answered, timed-out or withdrawn suggestion, an
  initiation, a scheduled run or walk): origin, action type, style, concrete action, outcome,
  reward, how long the answer took, and the thresholds and features of the last state before it.
- `ratings`: paper 002's survey rating and final Q-value per companion user and activity.
- `supports`: paper 001's supportive behaviours, given, declined (by the decision tree) and
  rewarded, one row each.
Their types, units and allowed values are in app/research/datapackage.py.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession

from app.participants.models import Participant
from app.research.export import Dataset, Filters, Step, _sessions
from app.scenarios.c25k.state import C25K_SCHEMA
from app.scenarios.companion import service as companion
from app.sessions.kinds import Scenario
from app.sessions.models import Session, SessionEvent

FEATURES = C25K_SCHEMA.names
KEYS = {
    "session_id": "the session",
    "participant_code": "the participant's pseudonymous code",
    "seq": "the event's order within the session",
    "at": "when, UTC, ISO 8601",
}
FEATURE_COLUMNS = {f.name: f"Table III, 0-1: {f.description}" for f in C25K_SCHEMA.features}


def _events(f: Filters, *types: str) -> Any:
    return _sessions(
        f,
        select(
            SessionEvent.session_id,
            Participant.code,
            SessionEvent.seq,
            SessionEvent.at,
            SessionEvent.type,
            SessionEvent.payload,
            Session.condition,
        )
        .join(Session, Session.id == SessionEvent.session_id)
        .join(Participant, Participant.id == Session.participant_id)
        .where(SessionEvent.type.in_(types))
        .order_by(SessionEvent.session_id, SessionEvent.seq),
    )


def _iso(at: datetime) -> str:
    return at.isoformat()


def _keys(row: Any) -> dict[str, Any]:
    return {"session_id": row[0], "participant_code": row[1], "seq": row[2], "at": _iso(row[3])}


def _features(state: dict[str, Any] | None) -> dict[str, Any]:
    values = (state or {}).get("features") or [None] * len(FEATURES)
    return dict(zip(FEATURES, values, strict=True))


def _state(row: Any) -> dict[str, Any]:
    p = row[5]
    segment = p.get("segment") or {}
    return {
        **_keys(row),
        "elapsed_s": p.get("elapsed_s"),
        "segment_index": segment.get("index"),
        "segment_kind": segment.get("kind"),
        "mode": p.get("mode"),
        "heart_rate_bpm": p.get("heart_rate_bpm"),
        "speed_kmh": p.get("speed_kmh"),
        "pre": p.get("pre"),
        **_features(p),
    }


def _decisions() -> Step:
    """Remembers, per session, the last state and when each suggestion was shown."""
    session: int | None = None
    last: dict[str, Any] | None = None
    shown: dict[str, datetime] = {}

    def step(row: Any) -> dict[str, Any] | None:
        nonlocal session, last, shown
        if row[0] != session:
            session, last, shown = row[0], None, {}
        kind, p = row[4], row[5]
        if kind == "state":
            last = p
            return None
        if kind == "suggestion":
            shown[str(p.get("id"))] = row[3]
            return None
        asked = shown.get(str(p.get("id"))) if p.get("id") is not None else None
        thresholds = (last or {}).get("thresholds") or {}
        return {
            **_keys(row),
            "suggestion_id": p.get("id"),
            "origin": p.get("origin"),
            "action_type": p.get("action_type"),
            "style": p.get("style"),
            "action": p.get("action"),
            "outcome": p.get("outcome"),
            "validation": p.get("validation"),
            "reward": p.get("reward"),
            "latency_s": None if asked is None else (row[3] - asked).total_seconds(),
            "mode": (last or {}).get("mode"),
            "elapsed_s": (last or {}).get("elapsed_s"),
            "threshold_style": thresholds.get("style"),
            "threshold_action_type": thresholds.get("action_type"),
            **_features(last),
        }

    return step


SUPPORT_EVENTS = {
    "support_given": "given",
    "support_declined": "declined",
    "support_rewarded": "rewarded",
}


def _support(row: Any) -> dict[str, Any]:
    p = row[5]
    return {
        **_keys(row),
        "condition": row[6],
        "event": SUPPORT_EVENTS[row[4]],
        **{k: p.get(k) for k in ("category", "arm", "probability", "rule", "reason")},
        **{k: p.get(k) for k in ("reward", "pace_s", "baseline_pace_s", "learned")},
    }


async def _ratings(db: AsyncSession, f: Filters) -> list[dict[str, Any]]:
    """Each companion user's survey and Q-values replayed from the log (the live evaluation's).
    Filtered by participant and condition; the date and study filters do not apply (a Q-value
    is the sum of every session's updates)."""
    people = [
        p
        for p in await companion.learned(db)
        if (f.participant is None or p["participant_code"] == f.participant)
        and (f.condition is None or p["condition"] == f.condition)
    ]
    return companion.rows(people)


TIDY: dict[str, Dataset] = {
    "states": Dataset(
        {
            **KEYS,
            "elapsed_s": "seconds since the session started",
            "segment_index": "the programme segment, from 0",
            "segment_kind": "warmup, walk, run or cooldown",
            "mode": "supervised or autonomous",
            "heart_rate_bpm": "heart rate, beats per minute (empty: no reading)",
            "speed_kmh": "treadmill speed, km/h (empty: no reading)",
            "pre": "the PRE answer so far: good, ok or not_great",
            **FEATURE_COLUMNS,
        },
        lambda f: _events(f, "state").where(Session.scenario == Scenario.C25K.value),
        expand=_state,
    ),
    "decisions": Dataset(
        {
            **KEYS,
            "suggestion_id": "the suggestion answered (empty: initiated by the instructor)",
            "origin": "learner, programme, instructor or heuristic",
            "action_type": "Table II action type (time, social, ..., run, walk)",
            "style": "positive, challenging, sympathetic or neutral",
            "action": "the concrete action (e.g. speed_up)",
            "outcome": "accepted, refused, not_now, passive_accepted, initiated, ...",
            "validation": "how the instructor validated it",
            "reward": "Algorithm 1: +1 initiated or accepted, 0 passive, -1 refused",
            "latency_s": "seconds from the suggestion to its answer (empty: initiated)",
            "mode": "supervised or autonomous, at the last state before",
            "elapsed_s": "seconds into the session at the last state before",
            "threshold_style": "the style learner's threshold at the last state before",
            "threshold_action_type": "the action-type learner's threshold then",
            **FEATURE_COLUMNS,
        },
        lambda f: _events(f, "state", "suggestion", "decision").where(
            Session.scenario == Scenario.C25K.value
        ),
        fold=_decisions,
    ),
    "ratings": Dataset(
        {
            "participant_code": "the companion user's pseudonymous code",
            "condition": "explicit (C1), implicit (C2) or combined (C3): of their last session",
            "activity": "one of paper 002's 15 activities",
            "category": "photos, videos or music",
            "survey_rating": "the initial survey's rating, 0-5 (empty: not rated)",
            "q_value": "the learned Q-value, 0-5 (Eq. 3 replayed from the log)",
            "updates": "how often the activity's Q-value was updated",
        },
        lambda f: None,
        source=_ratings,
    ),
    "supports": Dataset(
        {
            **KEYS,
            "condition": "personalised or random (paper 001, Section 4.2)",
            "event": "given, declined (by the decision tree) or rewarded",
            "category": "information, tangible, esteem or emotional",
            "arm": "the learner's arm, 0-3",
            "probability": "the probability of this draw (given, declined, rewarded)",
            "rule": "the difficulty rule that called for support",
            "reason": "declined: the decision tree's reason",
            "reward": "rewarded: the reward in [0, 1]",
            "pace_s": "rewarded: seconds per correct move after the support",
            "baseline_pace_s": "rewarded: the user's pre-interaction pace",
            "learned": "rewarded: whether the learner updated on it",
        },
        lambda f: _events(f, *SUPPORT_EVENTS),
        expand=_support,
    ),
}
