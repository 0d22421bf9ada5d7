"""POST /api/research/...: the papers' analyses on a file a researcher uploads (the CSV or JSON
Lines as the request body), for data that did not come from this server (app/research/imports).

The body limits are in app/web/limits.py: a whole study's ratings or
puzzles fit in 1 MiB many times over; an events export carries the 2 Hz states (about 5 MB a
30-minute session), so 16 MiB holds a few sessions and a whole study goes through the command
`insitu research distributions --events FILE`, which streams. A bad row answers 422 with its line.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, HTTPException, Request, Response, status
from pydantic import BaseModel

from app.auth.deps import require
from app.auth.models import Role, StaffAccount
from app.kit import workers
from app.kit.gates import Busy
from app.kit.state import AppState
from app.research import gates, imports
from app.scenarios.companion.evaluation import evaluate

router = APIRouter(tags=["research"])
ResearcherDep = Annotated[StaffAccount, Depends(require(Role.RESEARCHER, Role.ADMIN))]
CSV_BODY = {"content": {"text/csv": {"schema": {"type": "string"}}}, "required": True}


class BadRow(BaseModel):
    loc: list[str | int]  # ["body", line]
    msg: str
    type: str


class Refusal(BaseModel):
    """FastAPI's validation-error shape (app/errors.py), one entry per bad row."""

    detail: list[BadRow]


RESPONSES: dict[int | str, dict[str, Any]] = {
    413: {"description": "the file is over the route's limit (app/web/limits.py)"},
    422: {"model": Refusal, "description": "bad rows, each with its line (the header is 1)"},
    503: {"description": "as many analyses as the server runs at once (app/research/gates.py)"},
}


def _refuse(problems: list[dict[str, Any]]) -> HTTPException:
    return HTTPException(status.HTTP_422_UNPROCESSABLE_CONTENT, detail=problems)


def _lines(body: bytes) -> list[str]:
    try:
        text = body.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise _refuse(
            [{"loc": ["body"], "msg": "the file is not UTF-8", "type": "encoding"}]
        ) from error
    return text.splitlines(keepends=True)


async def _analyse(request: Request, work: Callable[[list[str]], Any]) -> Response:
    """Decode, parse, compute and encode the answer in a worker thread, as many at once as the
    analyses' gate lets: the live sessions keep the event loop (issue 31: a 475 MiB answer was
    encoded on it). The body is read only now, after the role was checked."""
    body = await request.body()  # bounded by the body limit before it is read

    def run() -> bytes:
        return json.dumps(work(_lines(body)), separators=(",", ":")).encode()

    try:
        async with gates.analyses(AppState(request.app)).enter():
            encoded = await workers.run(run)
    except Busy:
        raise gates.busy("analyses") from None
    except imports.TooMany as error:
        raise _refuse([{"loc": ["body"], "msg": str(error), "type": "too_many"}]) from error
    except imports.Refused as refused:
        problems = [
            {"loc": ["body", line], "msg": problem, "type": "bad_row"}
            for line, problem in refused.problems
        ]
        if refused.more:
            more = f"and {refused.more} more bad rows"
            problems.append({"loc": ["body"], "msg": more, "type": "too_many_errors"})
        raise _refuse(problems) from refused
    return Response(encoded, media_type="application/json")


@router.post("/companion/evaluate", openapi_extra={"requestBody": CSV_BODY}, responses=RESPONSES)
async def companion_evaluate(request: Request, _staff: ResearcherDep) -> Response:
    """Paper 002's evaluation of an uploaded CSV (`user,condition,activity,survey,q`): pooled
    (the paper's method) and per user, as `insitu companion evaluate`."""
    return await _analyse(request, lambda lines: evaluate(imports.read_ratings(lines)))


@router.post("/distributions", openapi_extra={"requestBody": CSV_BODY}, responses=RESPONSES)
async def distributions(
    request: Request,
    _staff: ResearcherDep,
    by: Literal["condition", "participant"] = "condition",
    format: Literal["csv", "jsonl"] = "csv",
) -> Response:
    """Figs. 4-5 of an uploaded events export (CSV, or JSON Lines with `format=jsonl`), in the
    shape of GET /api/research/distributions; at most 1,000 groups and 64 labels (422 past)."""
    jsonl = format == "jsonl"
    return await _analyse(
        request,
        lambda lines: imports.distributions(imports.read_events(lines, jsonl=jsonl), by=by),
    )


@router.post("/tutor", openapi_extra={"requestBody": CSV_BODY}, responses=RESPONSES)
async def tutor(request: Request, _staff: ResearcherDep) -> Response:
    """Paper 001's pre/post analysis of an uploaded puzzles CSV, as `insitu research tutor`."""
    return await _analyse(request, lambda lines: imports.tutor(imports.read_puzzles(lines)))
