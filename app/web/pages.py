"""GET /teach, /kiosk, /robot, /participants and the other pages, and the vendored assets
under /static (nothing external)."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import FileResponse, RedirectResponse

from app.settings import ROOT

FRONTEND = ROOT / "frontend"
router = APIRouter(include_in_schema=False)


def _page(name: str) -> FileResponse:
    return FileResponse(FRONTEND / f"{name}.html", media_type="text/html")


@router.get("/")
async def home() -> RedirectResponse:
    return RedirectResponse("/teach")


@router.get("/teach")
async def teach() -> FileResponse:
    return _page("teach")


@router.get("/kiosk")
async def kiosk() -> FileResponse:
    return _page("kiosk")


@router.get("/robot")
async def robot() -> FileResponse:
    return _page("robot")


@router.get("/nonogram")
async def nonogram() -> FileResponse:
    """The nonogram tutor's kiosk (paper 001)."""
    return _page("nonogram")


@router.get("/companion")
async def companion() -> FileResponse:
    """The activity companion's kiosk (paper 002)."""
    return _page("companion")


@router.get("/participants")
async def participants() -> FileResponse:
    """Staff's participant list: each person's picture for the kiosks, picked here."""
    return _page("participants")


@router.get("/research")
async def research() -> FileResponse:
    """The researcher's page: figures, tests, learning curves, replay, exports."""
    return _page("research")
