"""/api/studies: studies, enrolments and schedules (researchers write, staff read)."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Literal

from fastapi import APIRouter, Depends, HTTPException, status
from pydantic import BaseModel, ConfigDict, Field, model_validator

from app.auth.deps import AnyStaffDep, require
from app.auth.models import Role, StaffAccount
from app.deps import DbDep
from app.kit.ids import PathId
from app.participants.models import Participant
from app.studies import schedule as schedules
from app.studies import service
from app.studies.models import Study

router = APIRouter(prefix="/api/studies", tags=["studies"])
ResearcherDep = Annotated[StaffAccount, Depends(require(Role.RESEARCHER, Role.ADMIN))]


class StudyIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=120)
    description: str = Field(default="", max_length=2000)


class StudyOut(BaseModel):
    model_config = ConfigDict(from_attributes=True)
    id: int
    name: str
    description: str
    created_at: datetime


class EnrolmentIn(BaseModel):
    """Either the paper's protocol (Table IV), counterbalanced, or a schedule of your own."""

    model_config = ConfigDict(extra="forbid")
    protocol: Literal["paper_000"] | None = "paper_000"
    heuristic_first: bool = True
    sessions: int = Field(
        default=schedules.SESSIONS, ge=schedules.MIN_SESSIONS, le=schedules.SESSIONS
    )
    schedule: list[Literal["supervised", "autonomous", "heuristic"]] | None = None
    label: str | None = Field(default=None, max_length=32)  # e.g. "orange" or "purple"

    @model_validator(mode="after")
    def one_source(self) -> EnrolmentIn:
        if self.schedule is not None:
            schedules.check(list(self.schedule))
        elif self.protocol is None:
            raise ValueError("give a protocol or a schedule")
        else:  # its refusals are the client's to read (422), never a 500 at enrolment
            self.conditions()
        return self

    def conditions(self) -> list[str]:
        if self.schedule is not None:
            return list(self.schedule)
        return schedules.paper_000(heuristic_first=self.heuristic_first, sessions=self.sessions)


class EnrolmentOut(BaseModel):
    participant_id: int
    participant_code: str
    schedule: list[str]
    label: str | None
    sessions_done: int
    next_condition: str | None


class StudyDetail(StudyOut):
    participants: list[EnrolmentOut]


async def _study(db: DbDep, study_id: int) -> Study:
    study = await db.get(Study, study_id)
    if study is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no study {study_id}")
    return study


@router.post("", status_code=status.HTTP_201_CREATED)
async def create_study(body: StudyIn, db: DbDep, _staff: ResearcherDep) -> StudyOut:
    try:
        study = await service.create(db, name=body.name, description=body.description)
    except service.DuplicateStudy as error:
        raise HTTPException(status.HTTP_409_CONFLICT, detail=f"a study {error} exists") from error
    return StudyOut.model_validate(study)


@router.get("")
async def list_studies(db: DbDep, _staff: AnyStaffDep) -> list[StudyOut]:
    return [StudyOut.model_validate(s) for s in await service.list_studies(db)]


@router.get("/{study_id}")
async def get_study(study_id: PathId, db: DbDep, _staff: AnyStaffDep) -> StudyDetail:
    study = await _study(db, study_id)
    people = []
    for e in await service.enrolments(db, study_id=study_id):
        participant = await db.get(Participant, e.participant_id)
        assert participant is not None
        done = participant.runs_completed
        people.append(
            EnrolmentOut(
                participant_id=e.participant_id,
                participant_code=participant.code,
                schedule=e.schedule,
                label=e.label,
                sessions_done=await service.sessions_done(
                    db, study_id=study_id, participant_id=e.participant_id
                ),
                next_condition=e.schedule[done] if done < len(e.schedule) else None,
            )
        )
    return StudyDetail(**StudyOut.model_validate(study).model_dump(), participants=people)


@router.put("/{study_id}/participants/{participant_id}")
async def enrol(
    study_id: PathId, participant_id: PathId, body: EnrolmentIn, db: DbDep, _staff: ResearcherDep
) -> EnrolmentOut:
    """Enrol a participant with their schedule: the kiosk then starts the right condition."""
    await _study(db, study_id)
    participant = await db.get(Participant, participant_id)
    if participant is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no participant {participant_id}")
    e = await service.enrol(
        db,
        study_id=study_id,
        participant_id=participant_id,
        schedule=body.conditions(),
        label=body.label,
    )
    done = participant.runs_completed
    return EnrolmentOut(
        participant_id=participant_id,
        participant_code=participant.code,
        schedule=e.schedule,
        label=e.label,
        sessions_done=await service.sessions_done(
            db, study_id=study_id, participant_id=participant_id
        ),
        next_condition=e.schedule[done] if done < len(e.schedule) else None,
    )
