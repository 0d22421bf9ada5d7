"""GET /robot: the virtual robot's page (static, no external assets)."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import FileResponse

from app.settings import ROOT

FRONTEND = ROOT / "frontend"
router = APIRouter(tags=["robot"])


@router.get("/robot", include_in_schema=False)
async def robot_page() -> FileResponse:
    return FileResponse(FRONTEND / "robot.html", media_type="text/html")


@router.get("/static/robot.js", include_in_schema=False)
async def robot_script() -> FileResponse:
    return FileResponse(FRONTEND / "robot.js", media_type="text/javascript")
