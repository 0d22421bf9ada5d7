"""What kind of session it is: its scenario, its condition (paper 000's) and its status. Plain
enums, apart from the tables (models.py), so the scenarios' pure state machines can name them."""

from __future__ import annotations

import enum


class Condition(enum.StrEnum):
    """Paper 000, Section III.A: ML-Supervised, ML-Autonomous, Heuristic."""

    SUPERVISED = "supervised"
    AUTONOMOUS = "autonomous"
    HEURISTIC = "heuristic"


class Scenario(enum.StrEnum):
    """Which of the platform's systems a session runs (docs/architecture.md, "Three systems")."""

    C25K = "c25k"
    NONOGRAM = "nonogram"
    COMPANION = "companion"


class Status(enum.StrEnum):
    PENDING = "pending"
    RUNNING = "running"
    COMPLETED = "completed"
    ABORTED = "aborted"
