"""The export datasets: stable columns, documented, streamed row by row.

Participants appear by pseudonymous code only: no display names, no icons; the names they
have had are taken out of the events' name and speech fields (app/research/scrub.py).
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import AsyncIterator, Awaitable, Callable
from dataclasses import dataclass
from datetime import datetime
from typing import Any

from sqlalchemy import select, true
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.kit import cells
from app.learning.models import TrainingInstance
from app.participants.models import UNIT_FEATURES, Participant
from app.programme.models import ProgrammeRun, ProgrammeSegment
from app.research import scrub, stamps
from app.research.scrub import NAME_MARK
from app.sessions.models import Session, SessionEvent

PUZZLE_FIELDS = (
    *("phase", "index", "puzzle_id", "level", "cells"),
    *("seconds", "moves", "mistakes", "supports"),
)
BATCH = 1000  # rows fetched per round trip: memory stays flat however long the export


@dataclass(frozen=True)
class Filters:
    participant: str | None = None  # a participant code
    condition: str | None = None
    since: datetime | None = None
    until: datetime | None = None
    study: int | None = None


Step = Callable[[Any], dict[str, Any] | None]


@dataclass(frozen=True)
class Dataset:
    columns: dict[str, str]  # name -> meaning: the data dictionary
    query: Callable[[Filters], Any]  # a Select with the columns in order, then hidden ones
    # The record, its hidden columns and every participant's names in; the record out.
    scrub: Callable[..., dict[str, Any]] | None = None
    # Rows whose columns come out of an event's payload: the raw row in, the record out.
    expand: Callable[[Any], dict[str, Any]] | None = None
    # Rows that need what came before them (a decision, its suggestion and the last state): a
    # fresh step per export takes each raw row in order and gives a record or nothing.
    fold: Callable[[], Step] | None = None
    # Rows no single query gives (the companion's Q-values, replayed from the log): all at once.
    source: Callable[[AsyncSession, Filters], Awaitable[list[dict[str, Any]]]] | None = None


def _scrub_payload(
    record: dict[str, Any], payload: dict[str, Any], participant_id: int, names: scrub.Names
) -> dict[str, Any]:
    """Events carry the display name (and the robot says it); the export takes it out."""
    clean = scrub.scrub(record["type"], payload, names, participant_id)
    return {**record, "payload": json.dumps(clean, separators=(",", ":"))}


def _scrub_typed(dataset: str) -> Callable[..., dict[str, Any]]:
    """A dataset's columns of typed words (a stop reason) with every participant's names out."""
    columns = scrub.TYPED_COLUMNS[dataset]

    def clean(record: dict[str, Any], names: scrub.Names) -> dict[str, Any]:
        return {**record, **{c: names.typed(record[c]) for c in columns}}

    return clean


def _sessions(f: Filters, query: Any) -> Any:
    if f.participant is not None:
        query = query.where(Participant.code == f.participant)
    if f.condition is not None:
        query = query.where(Session.condition == f.condition)
    if f.since is not None:
        query = query.where(Session.started_at >= f.since)
    if f.until is not None:
        query = query.where(Session.started_at < f.until)
    if f.study is not None:
        query = query.where(Session.study_id == f.study)
    return query


DATASETS: dict[str, Dataset] = {
    "sessions": Dataset(
        {
            "session_id": "the session",
            "participant_code": "the participant's pseudonymous code",
            "week": "C25K week of the programme run (1-9)",
            "run": "run within the week (1-3)",
            "condition": "supervised (ML-S), autonomous (ML-A) or heuristic (H); for the "
            "nonogram tutor, personalised (Exp3) or random",
            "status": "pending, running, completed (it ran to its end: the C25K run's last "
            "segment, the tutor's post puzzle, the companion's session time) or aborted (it "
            "ended early: stopped by staff, ended by the watchdog, or closed after a restart)",
            "started_at": "start, UTC, ISO 8601",
            "ended_at": "end, UTC, ISO 8601",
            "end_reason": f"why it ended, in words (names read {NAME_MARK})",
            "scenario": "c25k (the exercise coach) or nonogram (the tutor of paper 001)",
            "study_id": "the study the session belongs to, if any",
        },
        lambda f: _sessions(
            f,
            select(
                Session.id,
                Participant.code,
                ProgrammeRun.week,
                ProgrammeRun.run,
                Session.condition,
                Session.status,
                Session.started_at,
                Session.ended_at,
                Session.end_reason,
                Session.scenario,
                Session.study_id,
            )
            .join(Participant, Participant.id == Session.participant_id)
            .outerjoin(ProgrammeRun, ProgrammeRun.id == Session.programme_run_id)
            .order_by(Session.id),
        ),
        _scrub_typed("sessions"),
    ),
    "events": Dataset(
        {
            "session_id": "the session",
            "participant_code": "the participant's pseudonymous code",
            "seq": "order within the session, from 1",
            "at": "when, UTC, ISO 8601",
            "type": "event type (docs/protocol.md lists them with their payloads)",
            "payload": f"the event's fields, as JSON; the participant's name reads {NAME_MARK}",
        },
        lambda f: _sessions(
            f,
            select(
                SessionEvent.session_id,
                Participant.code,
                SessionEvent.seq,
                SessionEvent.at,
                SessionEvent.type,
                SessionEvent.payload,
                # hidden: to scrub the participant's names from the payload
                SessionEvent.payload,
                Session.participant_id,
            )
            .join(Session, Session.id == SessionEvent.session_id)
            .join(Participant, Participant.id == Session.participant_id)
            .order_by(SessionEvent.session_id, SessionEvent.seq),
        ),
        _scrub_payload,
    ),
    "instances": Dataset(
        {
            "instance_id": "the training instance, in the order it was stored",
            "session_id": "the session it came from",
            "participant_code": "the participant's pseudonymous code",
            "event_id": "the decision event that gave it",
            "learner": "style or action_type",
            "label": "the style or action type (wait: do nothing)",
            "reward": "Algorithm 1: +1 initiated or accepted, 0 passive, -1 refused",
            "state": "the 20 Table III features as JSON (null: missing)",
            "feature_schema_version": "layout of state",
            "revoked": "true if the instructor undid the decision",
            "created_at": "when, UTC, ISO 8601",
        },
        lambda f: _sessions(
            f,
            select(
                TrainingInstance.id,
                TrainingInstance.session_id,
                Participant.code,
                TrainingInstance.event_id,
                TrainingInstance.learner,
                TrainingInstance.label,
                TrainingInstance.reward,
                TrainingInstance.state,
                TrainingInstance.feature_schema_version,
                TrainingInstance.revoked,
                TrainingInstance.created_at,
            )
            .join(Session, Session.id == TrainingInstance.session_id)
            .join(Participant, Participant.id == Session.participant_id)
            .order_by(TrainingInstance.id),
        ),
    ),
    "participants": Dataset(
        {
            "participant_code": "pseudonymous code",
            **{name: "Table III static feature, 0-1" for name in UNIT_FEATURES},
            "resting_heart_rate": "bpm",
            "time_on_programme_s": "seconds of sessions completed",
            "average_speed_kmh": "time-weighted average running speed",
            "best_speed_kmh": "personal best speed",
            "runs_completed": "programme runs completed",
        },
        lambda f: (
            select(
                Participant.code,
                *(getattr(Participant, n) for n in UNIT_FEATURES),
                Participant.resting_heart_rate,
                Participant.time_on_programme_s,
                Participant.average_speed_kmh,
                Participant.best_speed_kmh,
                Participant.runs_completed,
            )
            .where(true() if f.participant is None else Participant.code == f.participant)
            .order_by(Participant.code)
        ),
    ),
    "programme": Dataset(
        {
            "week": "C25K week",
            "run": "run within the week",
            "position": "1-27",
            "segment": "order within the run",
            "kind": "warmup, walk, run or cooldown",
            "seconds": "length",
        },
        lambda f: (
            select(
                ProgrammeRun.week,
                ProgrammeRun.run,
                ProgrammeRun.position,
                ProgrammeSegment.position,
                ProgrammeSegment.kind,
                ProgrammeSegment.seconds,
            )
            .join(ProgrammeSegment, ProgrammeSegment.programme_run_id == ProgrammeRun.id)
            .order_by(ProgrammeRun.position, ProgrammeSegment.position)
        ),
    ),
    "puzzles": Dataset(
        {
            "session_id": "the nonogram session",
            "participant_code": "the participant's pseudonymous code",
            "condition": "personalised (Exp3) or random (paper 001, Section 4.2)",
            "phase": "pre (alone, before), interaction (with the robot) or post (alone, after)",
            "index": "the puzzle's place in the protocol, from 1",
            "puzzle_id": "the puzzle of the shipped set (level-number)",
            "level": "easy (5x5), medium (8x8) or hard (10x10)",
            "cells": "cells in the grid",
            "seconds": "time to solve: the paper's task performance",
            "moves": "the user's moves (the robot's filled cells not counted)",
            "mistakes": "moves that disagreed with the solution",
            "supports": "supportive behaviours the robot gave during the puzzle",
        },
        lambda f: _sessions(
            f,
            select(Session.id, Participant.code, Session.condition, SessionEvent.payload)
            .join(Session, Session.id == SessionEvent.session_id)
            .join(Participant, Participant.id == Session.participant_id)
            .where(SessionEvent.type == "puzzle_solved")
            .order_by(SessionEvent.session_id, SessionEvent.seq),
        ),
        expand=lambda row: {
            "session_id": row[0],
            "participant_code": row[1],
            "condition": row[2],
            **{k: row[3].get(k) for k in PUZZLE_FIELDS},
        },
    ),
}


def _cell(value: Any) -> Any:
    if isinstance(value, datetime):
        return value.isoformat()
    if isinstance(value, dict | list):
        return json.dumps(value, separators=(",", ":"))
    return value


async def rows(
    sessionmaker: async_sessionmaker[AsyncSession], dataset: Dataset, filters: Filters
) -> AsyncIterator[dict[str, Any]]:
    """The dataset's rows, a batch at a time, each with its own short database session."""
    names = list(dataset.columns)
    async with sessionmaker() as db:
        offset = stamps.with_offset(db)
        if dataset.source is not None:
            for record in await dataset.source(db, filters):
                yield record
            return
        step = None if dataset.fold is None else dataset.fold()
        people = None
        if dataset.scrub is not None:
            people = await scrub.names_of(db)
        result = await db.stream(dataset.query(filters).execution_options(yield_per=BATCH))
        async for found_row in result:
            row = (
                found_row
                if offset
                else tuple(stamps.as_written(v, offset=False) for v in found_row)
            )
            if dataset.expand is not None:
                yield dataset.expand(row)
                continue
            if step is not None:
                if (found := step(row)) is not None:
                    yield found
                continue
            record = {name: _cell(value) for name, value in zip(names, row, strict=False)}
            if dataset.scrub is not None:
                record = dataset.scrub(record, *row[len(names) :], people)
            yield record


async def csv_lines(
    records: AsyncIterator[dict[str, Any]], columns: list[str]
) -> AsyncIterator[str]:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    async for record in records:
        writer.writerow(cells.escape_row(record))  # no cell a spreadsheet runs as a formula
        if buffer.tell() > 64 * 1024:
            yield buffer.getvalue()
            buffer.seek(0)
            buffer.truncate()
    yield buffer.getvalue()


async def jsonl_lines(records: AsyncIterator[dict[str, Any]]) -> AsyncIterator[str]:
    async for record in records:
        yield json.dumps(record, separators=(",", ":")) + "\n"
