"""POST /api/sessions/{id}/readings: a device's reading for a live session."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Depends, Header, HTTPException, Request, status

from app.deps import DbDep, StateDep
from app.kit.ids import PathId
from app.sensors import binding, service
from app.sensors.models import Device
from app.sensors.readings import ReadingIn, ReadingRejected
from app.sensors.sinks import READING_SINKS, ReadingSink

router = APIRouter(prefix="/api/sessions", tags=["sensors"])


async def current_device(
    db: DbDep, x_device_token: Annotated[str | None, Header()] = None
) -> Device:
    """The device whose token is in `X-Device-Token`; 401 otherwise."""
    device = None if x_device_token is None else await service.device_for(db, token=x_device_token)
    if device is None:
        raise HTTPException(
            status.HTTP_401_UNAUTHORIZED,
            detail="send the device's token in X-Device-Token (insitu device add)",
        )
    return device


DeviceDep = Annotated[Device, Depends(current_device)]


async def live_session(session_id: PathId, state: StateDep) -> ReadingSink:
    """The live session `session_id` of this process; 404 otherwise."""
    runner = state[READING_SINKS](session_id)
    if runner is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no live session {session_id}")
    return runner


LiveSessionDep = Annotated[ReadingSink, Depends(live_session)]


@router.post(
    "/{session_id}/readings",
    status_code=status.HTTP_202_ACCEPTED,
    responses={403: {"description": "not a sensor, or a sensor serving another session"}},
)
async def submit_reading(
    session_id: PathId,
    reading: ReadingIn,
    device: DeviceDep,
    runner: LiveSessionDep,
    request: Request,
) -> dict[str, Any]:
    refused = binding.refusal(
        request.app, device_id=device.id, role=device.role, session_id=session_id
    )
    if refused is not None:
        raise HTTPException(status.HTTP_403_FORBIDDEN, detail=refused)
    try:
        values = runner.submit(reading)
    except ReadingRejected as error:
        raise HTTPException(
            status.HTTP_422_UNPROCESSABLE_CONTENT,
            detail={"code": error.code, "kind": reading.kind, "message": str(error)},
        ) from error
    return {"accepted": reading.kind, "values": values, "device": device.name}
