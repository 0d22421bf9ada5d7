"""/api/research: the paper's figures and tests as JSON or CSV, and replay, for researchers."""

from __future__ import annotations

import csv
import io
import time
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, HTTPException, Query, Response, status
from pydantic import BaseModel, Field, field_validator

from app.auth.deps import require
from app.auth.models import Role, StaffAccount
from app.deps import DbDep, StateDep
from app.kit import cells, workers
from app.kit.gates import Busy
from app.kit.statistics import TooLong, compare_counts
from app.research import figures, gates, uploads
from app.research import replay as replays
from app.scenarios.c25k.state import C25K_SCHEMA
from app.settings import check_learner

router = APIRouter(prefix="/api/research", tags=["research"])
router.include_router(uploads.router)  # analyses of uploaded files, under the same prefix
ResearcherDep = Annotated[StaffAccount, Depends(require(Role.RESEARCHER, Role.ADMIN))]
Format = Literal["json", "csv"]
# A test runs in a worker thread, never on the event loop that ticks the live sessions at 2 Hz,
# and stops after 10 s (the pruned enumeration and SciPy's Monte Carlo answer in well under a
# second on the tables the studies make; the budget bounds a table nobody planned for).
COMPARE_BUDGET_S = 10.0


def _csv(rows: list[dict[str, Any]], columns: list[str]) -> Response:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    writer.writerows(cells.escape_row(row) for row in rows)  # a group may be a code "-P1"
    return Response(buffer.getvalue(), media_type="text/csv; charset=utf-8")


@router.get("/distributions", response_model=None)
async def distributions(
    db: DbDep,
    _staff: ResearcherDep,
    by: Literal["condition", "participant"] = "condition",
    format: Format = "json",
) -> dict[str, Any] | Response:
    """Normalised action distributions per condition (Fig. 4) or per participant (Fig. 5)."""
    report = await figures.distributions(db, by=by)
    if format == "json":
        return report
    rows = [
        {
            "group": name,
            "action": label,
            "count": g["counts"].get(label, 0),
            "share": g["distribution"][label],
        }
        for name, g in report["groups"].items()
        for label in report["labels"]
    ]
    return _csv(rows, ["group", "action", "count", "share"])


@router.get("/compare", responses={503: {"description": "the test ran past its time budget"}})
async def compare(
    state: StateDep,
    db: DbDep,
    _staff: ResearcherDep,
    a: Annotated[str, Query(max_length=32)],
    b: Annotated[str, Query(max_length=32)],
    by: Literal["participant", "condition"] = "participant",
) -> dict[str, Any]:
    """Do the action distributions of two participants (codes) or two conditions differ?"""
    counts = await figures.action_counts(db, by=by)
    missing = [x for x in (a, b) if x not in counts]
    if missing:
        raise HTTPException(
            status.HTTP_404_NOT_FOUND, detail=f"no executed actions for {', '.join(missing)}"
        )
    try:
        async with gates.analyses(state).enter():
            deadline = time.monotonic() + COMPARE_BUDGET_S
            result = await workers.run(compare_counts, counts[a], counts[b], deadline=deadline)
    except Busy:
        raise gates.busy("analyses") from None
    except TooLong as error:
        raise HTTPException(
            status.HTTP_503_SERVICE_UNAVAILABLE,
            detail=f"the test took longer than {COMPARE_BUDGET_S:g} s; compare fewer actions",
        ) from error
    return {
        "a": a,
        "b": b,
        "by": by,
        "p_value": result.p_value,
        "method": result.method,
        "columns": result.columns,
        "table": result.table,
    }


@router.get("/curves", response_model=None)
async def curves(
    db: DbDep,
    _staff: ResearcherDep,
    participant: Annotated[str | None, Query(max_length=32)] = None,
    format: Format = "json",
) -> list[dict[str, Any]] | Response:
    """Learning curves: per session, suggestions per minute, answers and the thresholds."""
    points = await figures.curves(db, participant=participant)
    if format == "json":
        return points
    columns = [
        *("session", "session_id", "participant_code", "condition", "started_at", "minutes"),
        *("suggestions", "suggestions_per_minute", "accepted", "refused", "not_now", "timeouts"),
        *("initiated", "autonomous", "acceptance", "threshold_style", "threshold_action_type"),
    ]
    return _csv(points, columns)


@router.get("/tutor", response_model=None)
async def tutor(
    db: DbDep, _staff: ResearcherDep, format: Format = "json"
) -> list[dict[str, Any]] | Response:
    """The nonogram tutor's outcome per session: pre and post solving times and their difference."""
    rows = await figures.tutor_outcomes(db)
    if format == "json":
        return rows
    columns = [
        *("session_id", "participant_code", "condition", "status", "pre_s", "post_s"),
        *("improvement_s", "interaction_puzzles", "interaction_s", "exp3_rounds"),
    ]
    return _csv(rows, columns)


class ReplayRequest(BaseModel):
    # Any learner that can be named: the shipped ones or an installed plug-in's (issue 32)
    learner: str = Field(default="tree", max_length=64)
    without: list[str] = Field(default_factory=list, max_length=20)
    participant: str | None = Field(default=None, max_length=32)

    @field_validator("learner")
    @classmethod
    def known_learner(cls, name: str) -> str:
        return check_learner(name)

    @field_validator("without")
    @classmethod
    def known_features(cls, names: list[str]) -> list[str]:
        unknown = sorted(set(names) - set(C25K_SCHEMA.names))
        if unknown:
            raise ValueError(f"unknown features: {', '.join(unknown)}")
        return names


@router.post("/replay")
async def replay(body: ReplayRequest, db: DbDep, _staff: ResearcherDep) -> dict[str, Any]:
    """Re-run a learner configuration over the logged decisions (see app.research.replay)."""
    decisions = await replays.logged_decisions(db, participant=body.participant)
    return await workers.run(
        replays.replay, decisions, classifier=body.learner, without=body.without
    )
