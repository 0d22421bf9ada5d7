"""What every scenario's sessions share, as the app holds it (app/kit/state.py)."""

from __future__ import annotations

from app.kit.state import Key
from app.sessions.desk import Desks
from app.sessions.engine import Engine

ENGINE: Key[Engine] = Key("engine")  # set when the app's lifespan starts
DESKS: Key[Desks] = Key("desks")  # every scenario's desk, by scenario
