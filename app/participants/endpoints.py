"""/api/participants: the user records, for staff only."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, HTTPException, Response, status

from app.auth.deps import AdminDep, AnyStaffDep, InstructorDep
from app.deps import DbDep
from app.kit.ids import PathId
from app.participants import service
from app.participants.icons import ICONS
from app.participants.models import Participant
from app.participants.schemas import ParticipantCreate, ParticipantOut, ParticipantUpdate

router = APIRouter(prefix="/api/participants", tags=["participants"])


async def load_participant(participant_id: PathId, db: DbDep, _staff: AnyStaffDep) -> Participant:
    participant = await service.get(db, participant_id)
    if participant is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no participant {participant_id}")
    return participant


ParticipantDep = Annotated[Participant, Depends(load_participant)]


def _conflict(error: service.DuplicateCode | service.PictureTaken) -> HTTPException:
    if isinstance(error, service.PictureTaken):
        return HTTPException(status.HTTP_409_CONFLICT, detail=str(error))
    return HTTPException(status.HTTP_409_CONFLICT, detail=f"the code {error} is taken")


@router.get("")
async def list_participants(db: DbDep, _staff: AnyStaffDep) -> list[ParticipantOut]:
    return [ParticipantOut.model_validate(p) for p in await service.list_participants(db)]


@router.get("/icons")
async def list_icons(_staff: AnyStaffDep) -> list[str]:
    """The pictures a participant can have, in the picker's order (app/participants/icons.py)."""
    return list(ICONS)


@router.post("", status_code=status.HTTP_201_CREATED)
async def create_participant(
    data: ParticipantCreate, db: DbDep, _staff: InstructorDep
) -> ParticipantOut:
    try:
        await service.refuse_taken_picture(db, icon=data.icon, name=data.display_name)
        participant = await service.create(db, data=data)
    except (service.DuplicateCode, service.PictureTaken) as error:
        raise _conflict(error) from error
    return ParticipantOut.model_validate(participant)


@router.get("/{participant_id}")
async def read_participant(participant: ParticipantDep) -> ParticipantOut:
    return ParticipantOut.model_validate(participant)


@router.patch("/{participant_id}")
async def update_participant(
    participant: ParticipantDep, data: ParticipantUpdate, db: DbDep, _staff: InstructorDep
) -> ParticipantOut:
    try:
        participant = await service.update(db, participant=participant, data=data)
    except (service.DuplicateCode, service.PictureTaken) as error:
        raise _conflict(error) from error
    return ParticipantOut.model_validate(participant)


@router.delete("/{participant_id}", status_code=status.HTTP_204_NO_CONTENT)
async def delete_participant(participant: ParticipantDep, db: DbDep, _staff: AdminDep) -> Response:
    try:
        await service.delete(db, participant=participant)
    except service.HasSessions as error:
        raise HTTPException(
            status.HTTP_409_CONFLICT, detail=f"participant {error} has sessions on record"
        ) from error
    return Response(status_code=status.HTTP_204_NO_CONTENT)
