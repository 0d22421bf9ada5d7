"""What the programme API answers."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict


class SegmentOut(BaseModel):
    model_config = ConfigDict(from_attributes=True)

    kind: Literal["warmup", "walk", "run", "cooldown"]
    seconds: int


class ProgrammeRunOut(BaseModel):
    model_config = ConfigDict(from_attributes=True)

    id: int
    week: int
    run: int
    position: int
    total_seconds: int
    segments: list[SegmentOut]
