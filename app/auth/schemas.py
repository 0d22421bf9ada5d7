"""Sign-in answers and staff accounts as the API shows them."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

from app.kit.roles import Role


class Token(BaseModel):
    access_token: str
    token_type: str = "bearer"


class StaffOut(BaseModel):
    model_config = ConfigDict(from_attributes=True)

    id: int
    email: str
    role: Role
