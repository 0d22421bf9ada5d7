"""GET /api/actions: Table II for the tablet's initiate grid."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from app.scenarios.c25k.actions import C25K_ACTIONS

router = APIRouter(prefix="/api", tags=["actions"])


@router.get("/actions")
async def actions() -> dict[str, Any]:
    space = C25K_ACTIONS
    return {
        "styles": list(space.styles),
        "action_types": list(space.action_types),
        "task_types": sorted(space.task_types),
        "eye_colours": dict(space.eye_colours),
        "pairings": [
            {"action_type": t, "style": s, "actions": list(actions)}
            for (t, s), actions in space.pairings.items()
        ],
    }
