"""What the session's events say: built from the runner's state, nothing stored here."""

from __future__ import annotations

import math
from collections.abc import Hashable
from typing import Any

from app.behaviour.manager import Performance
from app.learning.rewards import Validation, reward
from app.moderation.moderator import Candidate, Origin, Pending, Resolution
from app.programme.manager import Position
from app.scenarios.c25k.state import missing

KMH_PER_MPH = 1.609344


def state(
    *,
    features: tuple[float | None, ...],
    position: Position,
    heart_rate: float | None,
    speed_kmh: float | None,
    pre: str | None,
    mode: str,
    pending: Pending | None,
    robot_online: bool,
    speaking: bool,
    sensors: dict[str, dict[str, object]],
    thresholds: dict[str, float],
    readiness: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The 2 Hz state: Table III features, and the raw readings the tablet shows."""
    return {
        "features": list(features),
        "missing": list(missing(features)),
        "heart_rate_bpm": heart_rate,
        "speed_kmh": speed_kmh,
        "speed_mph": None if speed_kmh is None else round(speed_kmh / KMH_PER_MPH, 2),
        "pre": pre,
        "segment": {
            "index": position.index,
            "kind": position.segment.kind,
            "seconds": position.segment.seconds,
            "remaining_s": round(position.segment.seconds - position.elapsed_in_segment, 1),
        },
        "elapsed_s": round(position.session_elapsed, 1),
        "mode": mode,
        "pending": None if pending is None else pending.id,
        "robot": {"online": robot_online, "speaking": speaking},
        "sensors": sensors,
        "thresholds": thresholds,
        "readiness": readiness,
    }


def on_kiosk(state: dict[str, Any]) -> Hashable:
    """What the kiosk shows of a state (`frontend/kiosk.js`): the segment and its two clocks,
    in whole seconds as its `clock()` rounds them (`Math.round`: halves up). A state that shows
    what the last one did is not sent to it (issue 35): the kiosk's frames at 1 Hz, not 2."""
    segment = state["segment"]
    return (
        segment["index"],
        segment["kind"],
        _whole(segment["remaining_s"]),
        _whole(state["elapsed_s"]),
    )


def _whole(seconds: float) -> int:
    return max(0, math.floor(seconds + 0.5))


def suggestion(pending: Pending, *, utterance: str | None, started_at: float) -> dict[str, Any]:
    """A suggestion card: what, in which style, what the robot will say, why, until when."""
    c = pending.candidate
    return {
        "id": pending.id,
        "action_type": c.action_type,
        "style": c.style,
        "action": c.action,
        "origin": c.origin.value,
        "task": c.origin is Origin.PROGRAMME,
        "utterance": utterance,
        "why": c.why,
        "words": c.words,
        "expires_in_s": round(pending.expires_at - pending.created_at, 1),
        "expires_at_elapsed_s": round(pending.expires_at - started_at, 1),
    }


def decision(
    resolution: Resolution, validation: Validation | None, *, trained: bool
) -> dict[str, Any]:
    """A decision: what was suggested or initiated, how it was answered, what it taught."""
    c = resolution.candidate
    return {
        "id": resolution.pending_id,
        "action_type": c.action_type,
        "style": c.style,
        "action": c.action,
        "origin": c.origin.value,
        "outcome": resolution.outcome,
        "validation": None if validation is None else validation.value,
        "reward": None if validation is None else reward(validation),
        "trained": trained,
        "words": c.words,  # the card's why, kept with what became of it
    }


def executed(
    c: Candidate,
    validation: Validation | None,
    plan: Performance,
    *,
    eye_colour: str,
    dialogue: str,
) -> dict[str, Any]:
    """An action the robot performs: what it says (from which dialogue), why in the
    instructor's words (the card's, also when nobody saw a card: autonomous), its commands."""
    return {
        "action_type": c.action_type,
        "style": c.style,
        "action": c.action,
        "dialogue": dialogue,
        "origin": c.origin.value,
        "validation": None if validation is None else validation.value,
        "utterance": None if plan.utterance is None else plan.utterance.text,
        "utterance_index": None if plan.utterance is None else plan.utterance.index,
        "words": c.words,
        "eye_colour": eye_colour,
        "commands": [list(command) for command in plan.commands],
    }
