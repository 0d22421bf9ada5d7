"""POST /api/research/...: the papers' analyses on a file a researcher uploads (the CSV or JSON
Lines as the request body), for data that did not come from this server (app/research/imports).

The body limits are in app/web/limits.py: a whole study's ratings or
puzzles fit in 1 MiB many times over; an events export carries the 2 Hz states (about 5 MB a
30-minute session), so 16 MiB holds a few sessions and a whole study goes through the command
`insitu research distributions --events FILE`, which streams. A bad row answers 422 with its line.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Annotated, Any, Literal, TypeVar

from fastapi import APIRouter, Depends, HTTPException, Request, status

from app.auth.deps import require
from app.auth.models import Role, StaffAccount
from app.research import imports
from app.scenarios.companion.evaluation import evaluate

router = APIRouter(tags=["research"])
ResearcherDep = Annotated[StaffAccount, Depends(require(Role.RESEARCHER, Role.ADMIN))]
CSV_BODY = {"content": {"text/csv": {"schema": {"type": "string"}}}, "required": True}
T = TypeVar("T")


async def _lines(request: Request) -> list[str]:
    body = await request.body()  # bounded by the body limit before it is read
    try:
        text = body.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise HTTPException(
            status.HTTP_422_UNPROCESSABLE_CONTENT, detail="the file is not UTF-8"
        ) from error
    return text.splitlines(keepends=True)


async def _analyse(work: Callable[[], T]) -> T:
    """Parse and compute in a worker thread (the live sessions keep the event loop)."""
    try:
        return await asyncio.to_thread(work)
    except imports.Refused as refused:
        problems = [{"line": line, "problem": p} for line, p in refused.problems]
        raise HTTPException(
            status.HTTP_422_UNPROCESSABLE_CONTENT,
            detail={"problems": problems, "more": refused.more},
        ) from refused


@router.post("/companion/evaluate", openapi_extra={"requestBody": CSV_BODY})
async def companion_evaluate(request: Request, _staff: ResearcherDep) -> dict[str, Any]:
    """Paper 002's evaluation of an uploaded CSV (`user,condition,activity,survey,q`): pooled
    (the paper's method) and per user, as `insitu companion evaluate`."""
    lines = await _lines(request)
    return await _analyse(lambda: evaluate(imports.read_ratings(lines)))


@router.post("/distributions", openapi_extra={"requestBody": CSV_BODY})
async def distributions(
    request: Request,
    _staff: ResearcherDep,
    by: Literal["condition", "participant"] = "condition",
    format: Literal["csv", "jsonl"] = "csv",
) -> dict[str, Any]:
    """Figs. 4-5 of an uploaded events export (CSV, or JSON Lines with `format=jsonl`), in the
    shape of GET /api/research/distributions."""
    lines = await _lines(request)
    jsonl = format == "jsonl"
    return await _analyse(
        lambda: imports.distributions(imports.read_events(lines, jsonl=jsonl), by=by)
    )


@router.post("/tutor", openapi_extra={"requestBody": CSV_BODY})
async def tutor(request: Request, _staff: ResearcherDep) -> dict[str, Any]:
    """Paper 001's pre/post analysis of an uploaded puzzles CSV, as `insitu research tutor`."""
    lines = await _lines(request)
    return await _analyse(lambda: imports.tutor(imports.read_puzzles(lines)))
