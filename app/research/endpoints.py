"""GET /api/export/{dataset}?format=csv|jsonl: streamed exports for researchers."""

from __future__ import annotations

import asyncio
import json
import os
import shutil
import tempfile
import zipfile
from datetime import UTC, datetime
from pathlib import Path
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, HTTPException, Query, Request, status
from fastapi.responses import FileResponse, StreamingResponse
from starlette.background import BackgroundTask

from app.auth.deps import require
from app.auth.models import Role, StaffAccount
from app.kit.ids import PathId, QueryId
from app.research import recording
from app.research.export import DATASETS, Filters, csv_lines, jsonl_lines, rows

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
    request: Request,
    _staff: ResearcherDep,
    participant: Annotated[str | None, Query(max_length=32)] = None,
    condition: ConditionFilter | None = None,
    since: datetime | None = None,
    until: datetime | None = None,
    study: QueryId = None,
) -> FileResponse:
    """Every dataset as CSV, the data dictionary (JSON and Markdown), in one zip.

    Rows are written to a temporary file as they stream from the database, so memory stays
    flat however large the study; the file goes when the response has been sent.
    """
    filters = Filters(participant, condition, since, until, study)
    descriptor, name = tempfile.mkstemp(prefix="insitu-bundle-", suffix=".zip")
    os.close(descriptor)
    path = Path(name)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, dataset in DATASETS.items():
            with archive.open(f"{name}.csv", "w") as member:
                records = rows(request.app.state.sessionmaker, dataset, filters)
                async for chunk in csv_lines(records, list(dataset.columns)):
                    member.write(chunk.encode())
        # One MCAP recording per session the filters chose (Foxglove opens them).
        async for row in rows(request.app.state.sessionmaker, DATASETS["sessions"], filters):
            with tempfile.TemporaryFile() as spool:  # MCAP seeks back; a zip member cannot
                await recording.write_session(
                    request.app.state.sessionmaker, row["session_id"], spool
                )
                spool.seek(0)
                with archive.open(f"recordings/session-{row['session_id']}.mcap", "w") as member:
                    shutil.copyfileobj(spool, member)
        dictionary = {name: d.columns for name, d in DATASETS.items()}
        archive.writestr("dictionary.json", json.dumps(dictionary, indent=2))
        archive.writestr("README.md", _readme(dictionary, filters))
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    return FileResponse(
        path,
        media_type="application/zip",
        filename=f"insitu-bundle-{stamp}.zip",
        background=BackgroundTask(path.unlink, missing_ok=True),
    )


def _readme(dictionary: dict[str, dict[str, str]], filters: Filters) -> str:
    lines = ["# insitu export", "", "Participants appear by code only; names are scrubbed.", ""]
    lines += [
        "`recordings/session-<id>.mcap`: each session's log as an MCAP recording (Foxglove",
        "opens it): a channel per kind of event, at the log's times.",
        "",
    ]
    chosen = {k: v for k, v in vars(filters).items() if v is not None}
    lines += [f"Filters: {chosen or 'none'}", ""]
    for name, columns in dictionary.items():
        lines += [f"## {name}.csv", "", "| column | meaning |", "|---|---|"]
        lines += [f"| `{column}` | {meaning} |" for column, meaning in columns.items()]
        lines.append("")
    return "\n".join(lines)


@router.get("/sessions/{session_id}/mcap")
async def session_mcap(session_id: PathId, request: Request, _staff: ResearcherDep) -> FileResponse:
    """One session's log as an MCAP recording: a channel per kind of event, the log's times."""
    descriptor, name = tempfile.mkstemp(prefix="insitu-session-", suffix=".mcap")
    path = Path(name)
    with os.fdopen(descriptor, "wb") as output:
        written = await recording.write_session(request.app.state.sessionmaker, session_id, output)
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
    dataset: Literal["sessions", "events", "instances", "participants", "programme", "puzzles"],
    request: Request,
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
    records = rows(request.app.state.sessionmaker, chosen, filters)
    body: Any
    if format == "csv":
        body, media = csv_lines(records, list(chosen.columns)), "text/csv; charset=utf-8"
    else:
        body, media = jsonl_lines(records), "application/x-ndjson"
    headers = {"Content-Disposition": f'attachment; filename="insitu-{dataset}.{format}"'}
    return StreamingResponse(body, media_type=media, headers=headers)
