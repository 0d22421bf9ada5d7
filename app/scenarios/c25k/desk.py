"""The coach's live sessions, as the shared engine holds them (`Engine.live`)."""

from __future__ import annotations

from app.scenarios.c25k.runner import SessionRunner
from app.sessions.engine import Engine


def runners(engine: Engine) -> list[SessionRunner]:
    """Every live coach session of this process."""
    return [r for r in engine.live.values() if isinstance(r, SessionRunner)]


def runner(engine: Engine, session_id: int) -> SessionRunner | None:
    """The live coach session `session_id`, if this process runs it."""
    found = engine.live.get(session_id)
    return found if isinstance(found, SessionRunner) else None
