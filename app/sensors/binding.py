"""Which live session a sensor serves: a sensor posts readings for one session at a time.

Sensors are registered once (`insitu device add`) and are not paired to a treadmill, so the
first live session a sensor posts to binds it; until that session is no longer live here, its
readings for any other session are refused. Kiosk and robot tokens post no readings at all.
The binding lives in the process that runs the session (readings go there, see
`app/sensors/endpoints.py`); a restart or a takeover starts it afresh.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from app.kit.roles import DeviceKind
from app.kit.state import AppState, HasState, Key
from app.sensors.sinks import READING_SINKS


@dataclass
class Bindings:
    serves: dict[int, int] = field(default_factory=dict)  # device id -> session id

    def claim(self, device_id: int, session_id: int, *, live: Callable[[int], bool]) -> int | None:
        """Bind the sensor to this session if it serves no other live one; else that one."""
        bound = self.serves.get(device_id)
        if bound is not None and bound != session_id and live(bound):
            return bound
        self.serves[device_id] = session_id
        return None


BINDINGS: Key[Bindings] = Key("sensor_bindings")


def bindings(app: HasState) -> Bindings:
    return AppState(app).setdefault(BINDINGS, Bindings)


def refusal(app: HasState, *, device_id: int, role: str, session_id: int) -> str | None:
    """Why this device may not post readings for this session, or None if it may."""
    if role != DeviceKind.SENSOR:
        return f"a {role} device posts no readings: only sensors do"
    live_here = AppState(app)[READING_SINKS]
    bound = bindings(app).claim(device_id, session_id, live=lambda sid: live_here(sid) is not None)
    if bound is not None:
        return f"this sensor serves session {bound} while it runs"
    return None
