"""The participant and user record as the API reads and writes them."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, StringConstraints, field_validator

from app.participants.icons import IconName as Icon

Unit = Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)]
Code = Annotated[str, StringConstraints(strip_whitespace=True, pattern=r"^[A-Za-z0-9_-]{1,32}$")]
DisplayName = Annotated[str, StringConstraints(strip_whitespace=True, min_length=1, max_length=64)]
# Resting heart rates of healthy adults lie well inside this; outside it is a typing error.
RestingHeartRate = Annotated[int, Field(ge=25, le=150)]


class StaticRecord(BaseModel):
    """Table III's static features, collected before the programme. Each is required and may
    be null: "not known" (issue 33, item 12), said as such rather than left out by mistake; the
    state then leaves that feature out, as it does a missing reading."""

    extroversion: Unit | None
    agreeableness: Unit | None
    conscientiousness: Unit | None
    emotional_stability: Unit | None
    openness: Unit | None
    activity_level: Unit | None
    elaboration_self: Unit | None
    elaboration_expert: Unit | None
    resting_heart_rate: RestingHeartRate | None


class ParticipantCreate(StaticRecord):
    model_config = ConfigDict(extra="forbid")

    code: Code
    display_name: DisplayName
    icon: Icon


class ParticipantUpdate(BaseModel):
    """A partial update; every field optional; the record's features may be set to null (not
    known), the code, name and picture not."""

    model_config = ConfigDict(extra="forbid")

    code: Code | None = None
    display_name: DisplayName | None = None
    icon: Icon | None = None
    extroversion: Unit | None = None
    agreeableness: Unit | None = None
    conscientiousness: Unit | None = None
    emotional_stability: Unit | None = None
    openness: Unit | None = None
    activity_level: Unit | None = None
    elaboration_self: Unit | None = None
    elaboration_expert: Unit | None = None
    resting_heart_rate: RestingHeartRate | None = None

    @field_validator("code", "display_name", "icon")
    @classmethod
    def _not_null(cls, value: object) -> object:
        # Runs only for fields that were sent: leaving one out keeps it, sending null is an error.
        if value is None:
            raise ValueError("may be left out but not set to null")
        return value


class ParticipantOut(StaticRecord):
    model_config = ConfigDict(from_attributes=True)

    id: int
    code: str
    display_name: str
    icon: str
    time_on_programme_s: float
    average_speed_kmh: float | None
    best_speed_kmh: float | None
    runs_completed: int
    created_at: datetime
    updated_at: datetime
