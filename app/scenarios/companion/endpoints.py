"""The survey (instructors enter it) and paper 002's evaluation (researchers read it)."""

from __future__ import annotations

import csv
import io
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, HTTPException, Response, status
from pydantic import BaseModel, Field, field_validator

from app.auth.deps import AnyStaffDep, InstructorDep, require
from app.auth.models import Role, StaffAccount
from app.deps import DbDep
from app.kit import cells
from app.kit.ids import PathId
from app.participants.models import Participant
from app.scenarios.companion import service
from app.scenarios.companion.catalogue import ACTIVITIES, BY_NAME
from app.scenarios.companion.evaluation import Rated, evaluate, user_scores

router = APIRouter(tags=["companion"])
ResearcherDep = Annotated[StaffAccount, Depends(require(Role.RESEARCHER, Role.ADMIN))]


class Survey(BaseModel):
    """0-5 for each activity (Section 4.3's online survey); activities left out are unrated."""

    ratings: dict[str, Annotated[int, Field(ge=0, le=5)]]

    @field_validator("ratings")
    @classmethod
    def known_activities(cls, ratings: dict[str, int]) -> dict[str, int]:
        unknown = sorted(set(ratings) - set(BY_NAME))
        if unknown:
            raise ValueError(f"unknown activities: {', '.join(unknown)}")
        return ratings


@router.get("/api/activities")
async def activities(_staff: AnyStaffDep) -> list[dict[str, str]]:
    """The fifteen activities of paper 002, by category."""
    return [{"name": a.name, "category": a.category, "label": a.label} for a in ACTIVITIES]


async def _participant(db: DbDep, participant_id: int) -> Participant:
    participant = await db.get(Participant, participant_id)
    if participant is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no participant {participant_id}")
    return participant


@router.put("/api/participants/{participant_id}/survey", status_code=status.HTTP_204_NO_CONTENT)
async def put_survey(
    participant_id: PathId, body: Survey, db: DbDep, _staff: InstructorDep
) -> Response:
    await _participant(db, participant_id)
    await service.set_survey(db, participant_id=participant_id, ratings=body.ratings)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.get("/api/participants/{participant_id}/survey")
async def get_survey(participant_id: PathId, db: DbDep, _staff: AnyStaffDep) -> Survey:
    await _participant(db, participant_id)
    return Survey(ratings=await service.survey(db, participant_id=participant_id))


@router.get("/api/companion/evaluation", response_model=None)
async def evaluation(
    db: DbDep, _staff: ResearcherDep, format: Literal["json", "csv"] = "json"
) -> dict[str, Any] | Response:
    """RMSE and Spearman between survey and learned Q per participant, and per condition both
    pooled (paper 002's method) and as means over users; the engagement ANOVA and the
    update-count Kruskal-Wallis (app.scenarios.companion.evaluation); as CSV, one row per
    activity."""
    people = await service.learned(db)
    if format == "csv":
        buffer = io.StringIO()
        table = service.rows(people)
        columns = ["participant_code", "condition", "activity", "category", "survey_rating"]
        writer = csv.DictWriter(
            buffer, fieldnames=[*columns, "q_value", "updates"], lineterminator="\n"
        )
        writer.writeheader()
        writer.writerows(cells.escape_row(row) for row in table)  # codes may start with "-"
        return Response(buffer.getvalue(), media_type="text/csv; charset=utf-8")
    rated = [
        Rated(
            user=p["participant_code"],
            condition=p["condition"],
            survey=p["survey"],
            q=p["q"],
            updates=p["updates"],
            seconds=p["seconds"],
        )
        for p in people
        if p["survey"]
    ]
    return {
        "participants": [
            {**p, "scores": user_scores(p["survey"], p["q"]) if p["survey"] else None}
            for p in people
        ],
        **evaluate(rated),
    }
