"""Every package's tables, imported so that Alembic's metadata sees them all."""

from app.auth.models import StaffAccount
from app.db import Base
from app.learning.models import TrainingInstance
from app.participants.models import Participant
from app.programme.models import ProgrammeRun, ProgrammeSegment
from app.scenarios.companion.models import SurveyRating
from app.sensors.models import Device
from app.sessions.models import Session, SessionEvent, SessionLease
from app.studies.models import Enrolment, Study

__all__ = [
    "Base",
    "Device",
    "Enrolment",
    "Participant",
    "ProgrammeRun",
    "ProgrammeSegment",
    "Session",
    "SessionEvent",
    "SessionLease",
    "StaffAccount",
    "Study",
    "SurveyRating",
    "TrainingInstance",
]
