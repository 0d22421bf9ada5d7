"""Simulated sensors for demos and headless runs: a heart rate and a treadmill speed.

Heart rate rises on runs towards a target above the participant's resting rate and recovers on
walks (first-order response, 30 s time constant), with beat-to-beat noise; speed follows the
segment (walking or running pace) with noise. Seeded: the same seed gives the same readings.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import Protocol

TIME_CONSTANT_S = 30.0  # how fast heart rate follows effort


# Not frozen: two are made every tick of a headless run, and a frozen dataclass's __init__
# sets each field through object.__setattr__ (issue 32 item 6). Nothing changes one once made.
@dataclass(slots=True)
class FaceFrame:
    """One OpenFace frame: action-unit intensities (0-5), its confidence and success flag."""

    au12: float  # lip corner puller
    au25: float  # lips part
    au26: float  # jaw drop
    confidence: float
    success: bool


@dataclass(slots=True)
class Reading:
    heart_rate_bpm: float
    speed_kmh: float
    face: FaceFrame | None = None  # a simulated person's face; None: no camera


class SensorSource(Protocol):
    """What feeds a session its heart rate and speed when no device does."""

    def read(self, now: float, *, kind: str, elapsed_in_segment: float) -> Reading: ...


class SimulatedSensors:
    def __init__(
        self,
        *,
        resting_heart_rate: float,
        walk_kmh: float = 5.5,
        run_kmh: float = 8.5,
        seed: int = 0,
    ) -> None:
        self.resting = resting_heart_rate
        self.walk_kmh = walk_kmh
        self.run_kmh = run_kmh
        self._rng = random.Random(seed)
        self._hr = resting_heart_rate * 1.1
        self._last: float | None = None

    def _target(self, kind: str, elapsed_in_segment: float) -> tuple[float, float]:
        if kind == "run":
            # Effort climbs through a run: +70 % of resting, +5 % more per minute, to +110 %.
            rise = min(0.7 + 0.05 * elapsed_in_segment / 60, 1.1)
            return self.resting * (1 + rise), self.run_kmh
        if kind == "warmup":
            return self.resting * 1.3, self.walk_kmh * 0.9
        return self.resting * 1.4, self.walk_kmh

    def read(self, now: float, *, kind: str, elapsed_in_segment: float) -> Reading:
        """The reading at session time `now` while in a segment of `kind`."""
        target_hr, pace = self._target(kind, elapsed_in_segment)
        dt = 0.0 if self._last is None else max(now - self._last, 0.0)
        self._last = now
        self._hr += (target_hr - self._hr) * (1 - math.exp(-dt / TIME_CONSTANT_S))
        hr = self._hr + self._rng.gauss(0, 1.5)
        speed = max(pace + self._rng.gauss(0, 0.15), 0.0)
        return Reading(round(hr, 1), round(speed, 2))
