"""The live sessions that take readings, as the sensors see them.

They are the coach's runners, two floors up (`app/scenarios/c25k/`), so the sensors name them by
the one method they use and find them through a lookup the app shares at start (`app/main.py`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from app.kit.state import Key
from app.sensors.readings import FaceIn, HeartRateIn, SpeedIn


class ReadingSink(Protocol):
    """A live session that takes readings (the coach's runner); a refusal is ReadingRejected."""

    def submit(self, reading: HeartRateIn | SpeedIn | FaceIn) -> dict[str, float]: ...


# The live session of this process with that id, or None (not live here).
READING_SINKS: Key[Callable[[int], ReadingSink | None]] = Key("reading_sinks")
