"""The bundle's `datapackage.json`: every dataset as a Frictionless Table Schema resource.

Each column has its Table Schema type, its meaning (the data dictionary's text), a `unit` where
it has one, and its allowed values or range as constraints; each table its primary key and its
foreign keys (sessions to participants, every per-session table to sessions). A validator such
as `frictionless validate datapackage.json` checks the CSVs against it, and
`app.research.bundle.load_bundle` reads it to give each column its pandas dtype.
"""

from __future__ import annotations

from typing import Any

from app.participants.models import UNIT_FEATURES
from app.research.export import DATASETS as EVENT_DATASETS
from app.research.export import Dataset
from app.research.tidy import FEATURES, TIDY
from app.scenarios.c25k.actions import SOCIAL_TYPES, STYLES, TASK_TYPES
from app.scenarios.companion.catalogue import ACTIVITIES, CATEGORIES
from app.sessions.kinds import Condition, Scenario, Status
from app.sessions.models import COMPANION_CONDITIONS, TUTOR_CONDITIONS

DATASETS: dict[str, Dataset] = EVENT_DATASETS | TIDY  # every dataset the export serves
PROFILE = "tabular-data-package"

Field = dict[str, Any]


def _integer(low: int | None = None, high: int | None = None, **extra: Any) -> Field:
    return {"type": "integer", **_range(low, high), **extra}


def _number(unit: str | None = None, low: float | None = None, high: float | None = None) -> Field:
    return {"type": "number", **({"unit": unit} if unit else {}), **_range(low, high)}


def _range(low: float | None, high: float | None) -> Field:
    limits = {k: v for k, v in (("minimum", low), ("maximum", high)) if v is not None}
    return {"constraints": limits} if limits else {}


def _one_of(*values: str) -> Field:
    return {"type": "string", "constraints": {"enum": list(values)}}


STRING: Field = {"type": "string"}
UNIT: Field = _number(None, 0, 1)  # a Table III feature, normalised
SECONDS = _number("s", 0)
WHEN: Field = {"type": "datetime"}
CODE: Field = {"type": "string", "constraints": {"required": True, "maxLength": 32}}
ACTION_TYPES = _one_of(*SOCIAL_TYPES, *TASK_TYPES)
CONDITIONS = _one_of(*(c.value for c in Condition), *TUTOR_CONDITIONS, *COMPANION_CONDITIONS)
KEYS: dict[str, Field] = {
    "session_id": _integer(1),
    "participant_code": CODE,
    "seq": _integer(1),
    "at": WHEN,
}
STATE: dict[str, Field] = dict.fromkeys(FEATURES, UNIT)
OUTCOMES = (
    *("accepted", "refused", "not_now", "passive_accepted", "initiated", "restyled"),
    *("withdrawn", "autonomous", "scheduled", "heuristic"),
)
PER_SESSION = [("session_id", "sessions", "session_id")]

# dataset -> (its fields' types, its primary key, its foreign keys: column, table, column)
TABLES: dict[str, tuple[dict[str, Field], list[str], list[tuple[str, str, str]]]] = {
    "sessions": (
        {
            "session_id": _integer(1),
            "participant_code": CODE,
            "week": _integer(1, 9),
            "run": _integer(1, 3),
            "condition": CONDITIONS,
            "status": _one_of(*(s.value for s in Status)),
            "started_at": WHEN,
            "ended_at": WHEN,
            "end_reason": STRING,
            "scenario": _one_of(*(s.value for s in Scenario)),
            "study_id": _integer(1),
        },
        ["session_id"],
        [("participant_code", "participants", "participant_code")],
    ),
    "events": (
        {**KEYS, "type": STRING, "payload": {"type": "object"}},
        ["session_id", "seq"],
        PER_SESSION,
    ),
    "instances": (
        {
            "instance_id": _integer(1),
            "session_id": _integer(1),
            "participant_code": CODE,
            "event_id": _integer(1),
            "learner": STRING,
            "label": STRING,
            "reward": _number(None, -1, 1),
            "state": {"type": "array"},
            "feature_schema_version": _integer(1),
            "revoked": {"type": "boolean"},
            "created_at": WHEN,
        },
        ["instance_id"],
        PER_SESSION,
    ),
    "participants": (
        {
            "participant_code": CODE,
            **dict.fromkeys(UNIT_FEATURES, UNIT),
            "resting_heart_rate": _number("bpm", 0),
            "time_on_programme_s": SECONDS,
            "average_speed_kmh": _number("km/h", 0),
            "best_speed_kmh": _number("km/h", 0),
            "runs_completed": _integer(0),
        },
        ["participant_code"],
        [],
    ),
    "programme": (
        {
            "week": _integer(1, 9),
            "run": _integer(1, 3),
            "position": _integer(1, 27),
            "segment": _integer(1),
            "kind": _one_of("warmup", "walk", "run", "cooldown"),
            "seconds": SECONDS,
        },
        ["position", "segment"],
        [],
    ),
    "puzzles": (
        {
            "session_id": _integer(1),
            "participant_code": CODE,
            "condition": _one_of(*TUTOR_CONDITIONS),
            "phase": _one_of("pre", "interaction", "post"),
            "index": _integer(1),
            "puzzle_id": STRING,
            "level": _one_of("easy", "medium", "hard"),
            "cells": _integer(1),
            "seconds": SECONDS,
            "moves": _integer(0),
            "mistakes": _integer(0),
            "supports": _integer(0),
        },
        ["session_id", "index"],
        PER_SESSION,
    ),
    "states": (
        {
            **KEYS,
            "elapsed_s": SECONDS,
            "segment_index": _integer(0),
            "segment_kind": _one_of("warmup", "walk", "run", "cooldown"),
            "mode": _one_of("supervised", "autonomous"),
            "heart_rate_bpm": _number("bpm", 0),
            "speed_kmh": _number("km/h", 0),
            "pre": _one_of("good", "ok", "not_great"),
            **STATE,
        },
        ["session_id", "seq"],
        PER_SESSION,
    ),
    "decisions": (
        {
            **KEYS,
            "suggestion_id": STRING,
            "origin": _one_of("learner", "programme", "instructor", "heuristic"),
            "action_type": ACTION_TYPES,
            "style": _one_of(*STYLES),
            "action": STRING,
            "outcome": _one_of(*OUTCOMES),
            "validation": STRING,
            "reward": _integer(-1, 1),
            "latency_s": SECONDS,
            "mode": _one_of("supervised", "autonomous"),
            "elapsed_s": SECONDS,
            "threshold_style": UNIT,
            "threshold_action_type": UNIT,
            **STATE,
        },
        ["session_id", "seq"],
        PER_SESSION,
    ),
    "ratings": (
        {
            "participant_code": CODE,
            "condition": _one_of(*COMPANION_CONDITIONS),
            "activity": _one_of(*(a.name for a in ACTIVITIES)),
            "category": _one_of(*CATEGORIES),
            "survey_rating": _integer(0, 5),
            "q_value": _number(None, 0, 5),
            "updates": _integer(0),
        },
        ["participant_code", "activity"],
        [("participant_code", "participants", "participant_code")],
    ),
    "supports": (
        {
            **KEYS,
            "condition": _one_of(*TUTOR_CONDITIONS),
            "event": _one_of("given", "declined", "rewarded"),
            "category": _one_of("information", "tangible", "esteem", "emotional"),
            "arm": _integer(0, 3),
            "probability": UNIT,
            "rule": STRING,
            "reason": STRING,
            "reward": UNIT,
            "pace_s": SECONDS,
            "baseline_pace_s": SECONDS,
            "learned": {"type": "boolean"},
        },
        ["session_id", "seq"],
        PER_SESSION,
    ),
}


def resource(name: str) -> dict[str, Any]:
    """One dataset's resource: its CSV, its fields with meanings, its keys."""
    fields, primary, foreign = TABLES[name]
    meanings = DATASETS[name].columns
    if list(fields) != list(meanings):
        raise RuntimeError(f"{name}: the schema's columns are not the dataset's")
    return {
        "name": name,
        "path": f"{name}.csv",
        "profile": "tabular-data-resource",
        "format": "csv",
        "mediatype": "text/csv",
        "encoding": "utf-8",
        "schema": {
            "fields": [
                {"name": column, "description": meanings[column], **fields[column]}
                for column in fields
            ],
            "primaryKey": primary,
            "foreignKeys": [
                {"fields": [column], "reference": {"resource": table, "fields": [key]}}
                for column, table, key in foreign
            ],
        },
    }


def descriptor(filters: dict[str, Any]) -> dict[str, Any]:
    """The whole package: every dataset, and the filters the bundle was exported with."""
    return {
        "name": "insitu-export",
        "title": "insitu research export",
        "profile": PROFILE,
        "description": "Participants appear by pseudonymous code only; names are scrubbed. "
        f"Filters: {filters or 'none'}.",
        "resources": [resource(name) for name in DATASETS],
    }
