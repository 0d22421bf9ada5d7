"""The MCAP recording's channels and their JSON Schemas: every field of every event they carry,
typed, and required where the server always writes it (docs/protocol.md, "Events").

Foxglove plots a message's fields by name, so `/state` carries Table III's 20 features as an
object keyed by feature name (`/state.features.heart_rate`), in the paper's order, rather than
the log's unnamed array. A channel that carries several event types requires each type's own
fields (`if` its `type`, `then` its fields); an event type this list does not know still
validates, with only the envelope (`seq`, `type`, `at`) required.
"""

from __future__ import annotations

import json
from typing import Any

from app.scenarios.c25k.state import C25K_SCHEMA

READINGS = "/readings"
OTHERS = "/session"
# The event types each channel carries; anything else (session_started, segment_started, the
# tutor's and companion's events) goes on /session, so nothing logged is left out.
TOPICS = {
    "state": "/state",
    "suggestion": "/suggestion",
    "decision": "/decision",
    "action_executed": "/robot",
    "robot_error": "/robot",
    "robot_online": "/robot",
    "subtitle": "/subtitle",
}
READING_FIELDS = ("heart_rate_bpm", "speed_kmh", "speed_mph", "sensors")

S: dict[str, Any] = {"type": "string"}
N: dict[str, Any] = {"type": "number"}
INT: dict[str, Any] = {"type": "integer"}
B: dict[str, Any] = {"type": "boolean"}
ANY: dict[str, Any] = {}
OBJECT: dict[str, Any] = {"type": "object"}
ARRAY: dict[str, Any] = {"type": "array"}


def _or_null(spec: dict[str, Any]) -> dict[str, Any]:
    return {**spec, "type": [spec["type"], "null"]}


UNIT = {"type": ["number", "null"], "minimum": 0, "maximum": 1}
FEATURES = {
    "type": "object",
    "description": "Table III, each feature in [0, 1] by its name (null: missing)",
    "properties": {f.name: {**UNIT, "description": f.description} for f in C25K_SCHEMA.features},
    "required": list(C25K_SCHEMA.names),
}
ENVELOPE = {
    "seq": {"type": "integer", "minimum": 1, "description": "order in the session's log"},
    "type": {"type": "string", "description": "event type (docs/protocol.md)"},
    "at": {"type": "string", "format": "date-time", "description": "UTC, with its offset"},
}
# Per event type: each field's schema; every one of them is required.
EVENTS: dict[str, dict[str, dict[str, Any]]] = {
    "state": {
        "features": FEATURES,
        "missing": {"type": "array", "items": S},
        "heart_rate_bpm": _or_null(N),
        "speed_kmh": _or_null(N),
        "speed_mph": _or_null(N),
        "pre": {"enum": ["good", "ok", "not_great", None]},
        "segment": {
            "type": "object",
            "properties": {"index": INT, "kind": S, "seconds": N, "remaining_s": N},
            "required": ["index", "kind", "seconds", "remaining_s"],
        },
        "elapsed_s": N,
        "mode": S,
        "pending": _or_null(S),
        "robot": {
            "type": "object",
            "properties": {"online": B, "speaking": B},
            "required": ["online", "speaking"],
        },
        "sensors": OBJECT,
        "thresholds": OBJECT,
        "readiness": _or_null(OBJECT),
    },
    "suggestion": {
        **{k: S for k in ("id", "action_type", "style", "action", "origin")},
        "task": B,
        "utterance": _or_null(S),
        "why": ANY,
        "words": _or_null(S),
        "expires_in_s": N,
        "expires_at_elapsed_s": N,
    },
    "decision": {
        "id": _or_null(S),
        **{k: S for k in ("action_type", "style", "action", "origin", "outcome")},
        "validation": _or_null(S),
        "reward": _or_null(N),
        "trained": B,
    },
    "action_executed": {
        **{k: S for k in ("action_type", "style", "action", "origin", "dialogue", "eye_colour")},
        "validation": _or_null(S),
        "utterance": _or_null(S),
        "utterance_index": _or_null(INT),
        "commands": {"type": "array", "items": {"type": "array"}},
    },
    "robot_error": {"message": S, "command": ANY},
    "robot_online": {"robot": ANY},
    "subtitle": {"text": S},
    "segment_started": {"index": INT, "kind": S, "seconds": N},
    "pre_prompt": {"question": S, "answers": ARRAY},
    "pre_answered": {"answer": S},
    "mode_changed": {"mode": S},
    "quiet_tick": {"instances": INT},
    "decision_undone": {"outcome": S, "instances": INT, "rebuilt": B},
    "session_resumed": {"owner": S, "elapsed_s": N, "after_seq": INT, "handed_over": B},
    "session_handed_over": {"owner": S, "elapsed_s": N},
    "loop_restarted": {"cause": S, "stalled_s": N, "restarts": INT},
    "session_ended": {"status": {"enum": ["completed", "aborted"]}, "reason": S, "summary": ANY},
    # the tutor's (paper 001)
    "puzzle_started": {
        **{"phase": S, "index": INT, "of": INT, "puzzle": OBJECT, "board": ARRAY},
        **{"rows_state": ARRAY, "columns_state": ARRAY},
    },
    "move": {"row": INT, "column": INT, "mark": S, "by": S, "correct": B, "seconds": N},
    "difficulty": {"rule": S},
    "support_given": {"category": S, "arm": INT, "probability": N, "condition": S, "rule": S},
    "support_declined": {"category": S, "arm": INT, "probability": N, "reason": S},
    "support_rewarded": {"category": S, "arm": INT, "reward": N, "learned": B},
    "puzzle_solved": {
        **{"phase": S, "index": INT, "puzzle_id": S, "level": S, "cells": INT, "seconds": N},
        **{"moves": INT, "mistakes": INT, "supports": INT},
    },
    "tutor_finished": {"condition": S, "puzzles": ANY},
    # the companion's (paper 002)
    "menu_opened": {"categories": ANY, "timeout_s": N},
    "activity_announced": {"activity": S, "label": S, "by": S, "text": S},
    "activity_started": {"activity": S, "category": S, "by": S, "items": ARRAY, "seconds": N},
    "item_shown": {"index": INT, "activity": S},
    "activity_paused": {"activity": S, "source": S},
    "activity_resumed": {"activity": S},
    "activity_finished": {"activity": S, "by": S, "completed": B, "execution_s": N},
    "rating_requested": {"activity": S, "text": S},
    "rating_timeout": {},
    "q_updated": {"activity": S, "reward": _or_null(N), "q_before": N, "q_after": N},
    "companion_finished": {"condition": S, "seconds": N, "activities": INT},
}
# session_started differs by scenario: the coach's names the run, the others their scenario.
STARTED = [
    {"participant_id": INT, "week": INT, "run": INT, "condition": S, "segments": ARRAY},
    {"scenario": S, "name": S},
]
DESCRIPTIONS = {
    "/state": "the 2 Hz state: Table III's 20 features by name (null: missing) and readings",
    "/suggestion": "an action the learner or the programme proposes",
    "/decision": "what became of a suggestion, with Algorithm 1's reward",
    "/robot": "robot commands (action_executed), their failures and recovery",
    "/subtitle": "what the robot said, as the kiosk showed it",
    OTHERS: "every other logged event: start, segments, PRE, mode, the tutor's and the "
    "companion's, end",
    READINGS: "derived: the sensor values of each state event (not a logged event)",
}
TITLES = {topic: "insitu." + topic.strip("/") for topic in DESCRIPTIONS}
TITLES[OTHERS] = "insitu.event"


def _variant(event_type: str | None, fields: dict[str, dict[str, Any]]) -> dict[str, Any]:
    then = {"properties": fields, "required": list(fields)}
    if event_type is None:
        return then
    return {"if": {"properties": {"type": {"const": event_type}}}, "then": then}


def types_of(topic: str) -> list[str]:
    if topic == OTHERS:
        return [t for t in EVENTS if t not in TOPICS]
    return [t for t, on in TOPICS.items() if on == topic]


def schema(topic: str) -> dict[str, Any]:
    """The channel's JSON Schema (draft 2020-12)."""
    spec: dict[str, Any] = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": TITLES[topic],
        "description": DESCRIPTIONS[topic],
        "type": "object",
        "properties": dict(ENVELOPE),
        "required": list(ENVELOPE),
    }
    if topic == READINGS:
        fields = {name: _or_null(N) for name in READING_FIELDS[:3]} | {"sensors": OBJECT}
        spec["properties"] |= fields
        spec["required"] += list(fields)
        return spec
    spec["allOf"] = [_variant(t, EVENTS[t]) for t in types_of(topic)]
    if topic == OTHERS:
        started = {"anyOf": [_variant(None, fields) for fields in STARTED]}
        spec["allOf"].append(
            {"if": {"properties": {"type": {"const": "session_started"}}}, "then": started}
        )
    return spec


def encoded(topic: str) -> bytes:
    return json.dumps(schema(topic)).encode()


def named(features: Any) -> Any:
    """The state's features by Table III's names (a list of another length stays a list)."""
    if isinstance(features, list) and len(features) == len(C25K_SCHEMA.names):
        return dict(zip(C25K_SCHEMA.names, features, strict=True))
    return features
