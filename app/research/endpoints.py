"""GET /api/export/{dataset}?format=csv|jsonl: streamed exports for researchers."""

from __future__ import annotations

import asyncio
import os
import tempfile
from datetime import UTC, datetime
from pathlib import Path
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, HTTPException, Query, status
from fastapi.responses import FileResponse, StreamingResponse
from starlette.background import BackgroundTask

from app.auth.deps import require
from app.auth.models import Role, StaffAccount
from app.deps import SessionmakerDep
from app.kit.ids import PathId, QueryId
from app.research import bundling, recording
from app.research.datapackage import DATASETS
from app.research.export import Filters, csv_lines, jsonl_lines, rows

router = APIRouter(prefix="/api/export", tags=["research"])
ResearcherDep = Annotated[StaffAccount, Depends(require(Role.RESEARCHER, Role.ADMIN))]


@router.get("/dictionary")
async def dictionary(_staff: ResearcherDep) -> dict[str, dict[str, str]]:
    """Every dataset's columns and what they mean."""
    return {name: dataset.columns for name, dataset in DATASETS.items()}


ConditionFilter = Literal[
    "supervised",
    "autonomous",
    "heuristic",
    "personalised",
    "random",
    "explicit",
    "implicit",
    "combined",
]


@router.get("/bundle")
async def bundle(
    sessionmaker: SessionmakerDep,
    _staff: ResearcherDep,
    participant: Annotated[str | None, Query(max_length=32)] = None,
    condition: ConditionFilter | None = None,
    since: datetime | None = None,
    until: datetime | None = None,
    study: QueryId = None,
) -> FileResponse:
    """Every dataset as CSV, described by a Frictionless `datapackage.json` (types, units,
    allowed values, keys), the data dictionary (JSON and Markdown), in one zip.

    Rows are written to a temporary file as they stream from the database, so memory stays
    flat however large the study; the file goes when the response has been sent.
    """
    filters = Filters(participant, condition, since, until, study)
    descriptor, name = tempfile.mkstemp(prefix="insitu-bundle-", suffix=".zip")
    os.close(descriptor)
    path = Path(name)
    await bundling.write_bundle(sessionmaker, filters, path)
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    return FileResponse(
        path,
        media_type="application/zip",
        filename=f"insitu-bundle-{stamp}.zip",
        background=BackgroundTask(path.unlink, missing_ok=True),
    )


@router.get("/sessions/{session_id}/mcap")
async def session_mcap(
    session_id: PathId, sessionmaker: SessionmakerDep, _staff: ResearcherDep
) -> FileResponse:
    """One session's log as an MCAP recording: a channel per kind of event, the log's times."""
    descriptor, name = tempfile.mkstemp(prefix="insitu-session-", suffix=".mcap")
    path = Path(name)
    with os.fdopen(descriptor, "wb") as output:
        written = await recording.write_session(sessionmaker, session_id, output)
    if written is None:
        await asyncio.to_thread(path.unlink, missing_ok=True)
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no session {session_id}")
    return FileResponse(
        path,
        media_type="application/x-mcap",
        filename=f"insitu-session-{session_id}.mcap",
        background=BackgroundTask(path.unlink, missing_ok=True),
    )


@router.get("/{dataset}")
async def export(
    dataset: Literal[
        "sessions",
        "events",
        "instances",
        "participants",
        "programme",
        "puzzles",
        "states",
        "decisions",
        "ratings",
        "supports",
    ],
    sessionmaker: SessionmakerDep,
    _staff: ResearcherDep,
    format: Literal["csv", "jsonl"] = "csv",
    participant: Annotated[str | None, Query(max_length=32)] = None,
    condition: ConditionFilter | None = None,
    since: datetime | None = None,
    until: datetime | None = None,
    study: QueryId = None,
) -> StreamingResponse:
    chosen = DATASETS.get(dataset)
    if chosen is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no dataset {dataset}")
    filters = Filters(participant, condition, since, until, study)
    records = rows(sessionmaker, chosen, filters)
    body: Any
    if format == "csv":
        body, media = csv_lines(records, list(chosen.columns)), "text/csv; charset=utf-8"
    else:
        body, media = jsonl_lines(records), "application/x-ndjson"
    headers = {"Content-Disposition": f'attachment; filename="insitu-{dataset}.{format}"'}
    return StreamingResponse(body, media_type=media, headers=headers)
