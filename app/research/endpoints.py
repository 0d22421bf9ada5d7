"""GET /api/export/{dataset}?format=csv|jsonl: streamed exports for researchers."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, HTTPException, Query, Request, status
from fastapi.responses import StreamingResponse

from app.auth.deps import require
from app.auth.models import Role, StaffAccount
from app.research.export import DATASETS, Filters, csv_lines, jsonl_lines, rows

router = APIRouter(prefix="/api/export", tags=["research"])
ResearcherDep = Annotated[StaffAccount, Depends(require(Role.RESEARCHER, Role.ADMIN))]


@router.get("/dictionary")
async def dictionary(_staff: ResearcherDep) -> dict[str, dict[str, str]]:
    """Every dataset's columns and what they mean."""
    return {name: dataset.columns for name, dataset in DATASETS.items()}


@router.get("/{dataset}")
async def export(
    dataset: Literal["sessions", "events", "instances", "participants", "programme", "puzzles"],
    request: Request,
    _staff: ResearcherDep,
    format: Literal["csv", "jsonl"] = "csv",
    participant: Annotated[str | None, Query(max_length=32)] = None,
    condition: Literal["supervised", "autonomous", "heuristic", "personalised", "random"]
    | None = None,
    since: datetime | None = None,
    until: datetime | None = None,
) -> StreamingResponse:
    chosen = DATASETS.get(dataset)
    if chosen is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no dataset {dataset}")
    filters = Filters(participant, condition, since, until)
    records = rows(request.app.state.sessionmaker, chosen, filters)
    body: Any
    if format == "csv":
        body, media = csv_lines(records, list(chosen.columns)), "text/csv; charset=utf-8"
    else:
        body, media = jsonl_lines(records), "application/x-ndjson"
    headers = {"Content-Disposition": f'attachment; filename="insitu-{dataset}.{format}"'}
    return StreamingResponse(body, media_type=media, headers=headers)
