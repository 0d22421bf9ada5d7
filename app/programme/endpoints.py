"""/api/programme: the Couch-to-5K runs; public, it holds nobody's data."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, HTTPException, Path, status

from app.deps import DbDep, SettingsDep
from app.kit.ids import MAX_ID
from app.programme import service
from app.programme.schemas import ProgrammeRunOut

router = APIRouter(prefix="/api/programme", tags=["programme"])


@router.get("")
async def list_runs(db: DbDep, settings: SettingsDep) -> list[ProgrammeRunOut]:
    return await service.list_runs(db, include_cooldown=settings.programme.include_cooldown)


@router.get("/{week}/{run}")
async def read_run(
    week: Annotated[int, Path(le=MAX_ID, ge=-MAX_ID)],
    run: Annotated[int, Path(le=MAX_ID, ge=-MAX_ID)],
    db: DbDep,
    settings: SettingsDep,
) -> ProgrammeRunOut:
    found = await service.get_run(
        db, week=week, run=run, include_cooldown=settings.programme.include_cooldown
    )
    if found is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no run {run} in week {week}")
    return found
