"""Readings as devices send them, their validation, and the latest of each kind per session.

A reading that cannot be physiology (heart rate outside 25-250 bpm, speed outside 0-30 km/h),
is not a finite number, comes from the future or out of order, or is a face frame OpenFace
itself did not trust, is rejected with a message that names it, counted, and never reaches
the state. A kind that has been silent longer than its stale limit counts as missing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import datetime, timedelta
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from app.kit.errors import DomainError
from app.sensors.simulated import Reading

KMH_PER_MPH = 1.609344
HEART_RATE_RANGE = (25.0, 250.0)
SPEED_RANGE_KMH = (0.0, 30.0)
RR_RANGE_S = (0.2, 3.0)  # 20-300 bpm beat to beat
AU_RANGE = (0.0, 5.0)  # OpenFace intensities
FUTURE_SLACK = timedelta(seconds=5)  # clocks differ; more than this is a wrong clock
MIN_FACE_CONFIDENCE = 0.8
STALE_AFTER_S = {"heart_rate": 10.0, "speed": 10.0, "face": 5.0}
_HR_LOW, _HR_HIGH = HEART_RATE_RANGE
_KMH_LOW, _KMH_HIGH = SPEED_RANGE_KMH

Finite = Annotated[float, Field(allow_inf_nan=False)]


class HeartRateIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    kind: Literal["heart_rate"]
    bpm: Finite
    rr_intervals: list[Finite] = Field(default_factory=list, max_length=16)
    at: datetime | None = None


class SpeedIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    kind: Literal["speed"]
    value: Finite
    unit: Literal["kmh", "mph"] = "kmh"
    at: datetime | None = None


class FaceIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    kind: Literal["face"]
    au12: Finite  # lip corner puller
    au25: Finite  # lips part
    au26: Finite  # jaw drop
    confidence: Finite
    success: bool
    at: datetime | None = None


ReadingIn = Annotated[HeartRateIn | SpeedIn | FaceIn, Field(discriminator="kind")]


class ReadingRejected(DomainError):
    """A refusal with its code (app/kit/errors.py)."""


def _within(name: str, value: float, bounds: tuple[float, float], unit: str) -> None:
    low, high = bounds
    if not math.isfinite(value) or not low <= value <= high:
        raise ReadingRejected(
            "out_of_range", f"{name} {value:g} {unit} is outside {low:g}-{high:g} {unit}"
        )


def _heart_values(bpm: float) -> dict[str, float]:
    _within("heart rate", bpm, HEART_RATE_RANGE, "bpm")
    return {"bpm": bpm}


def _speed_values(kmh: float) -> dict[str, float]:
    _within("speed", kmh, SPEED_RANGE_KMH, "km/h")
    return {"kmh": round(kmh, 3)}


def values_of(reading: HeartRateIn | SpeedIn | FaceIn) -> dict[str, float]:
    """The checked values a reading gives, in the units the state uses (km/h, bpm, AU)."""
    if isinstance(reading, HeartRateIn):
        values = _heart_values(reading.bpm)
        for rr in reading.rr_intervals:
            _within("RR interval", rr, RR_RANGE_S, "s")
        return values
    if isinstance(reading, SpeedIn):
        return _speed_values(reading.value * (KMH_PER_MPH if reading.unit == "mph" else 1.0))
    return _face_values(
        reading.au12, reading.au25, reading.au26, reading.confidence, reading.success
    )


def _face_values(
    au12: float, au25: float, au26: float, confidence: float, success: bool
) -> dict[str, float]:
    if not success or confidence < MIN_FACE_CONFIDENCE:
        raise ReadingRejected(
            "low_confidence",
            f"face frame with success={success} and confidence {confidence:g} "
            f"(needs success and {MIN_FACE_CONFIDENCE:g})",
        )
    _within("AU12", au12, AU_RANGE, "")
    _within("AU25", au25, AU_RANGE, "")
    _within("AU26", au26, AU_RANGE, "")
    return {"au12": au12, "mouth": max(au25, au26)}


@dataclass(slots=True)
class Latest:
    values: dict[str, float]
    at: datetime  # device time if sent, else arrival
    received: float  # session clock


@dataclass
class SensorHub:
    """The latest accepted reading of each kind, with counts, for one session."""

    latest: dict[str, Latest] = field(default_factory=dict)
    accepted: dict[str, int] = field(default_factory=dict)
    rejected: dict[str, int] = field(default_factory=dict)

    def submit(
        self, reading: HeartRateIn | SpeedIn | FaceIn, *, now: float, wall: datetime
    ) -> dict[str, float]:
        """Check a reading and keep it; raises ReadingRejected (and counts it) if it is bad."""
        try:
            values = values_of(reading)
            at = wall if reading.at is None else reading.at
            if at.tzinfo is None:
                raise ReadingRejected("bad_time", "a reading's time must carry a time zone")
            if at > wall + FUTURE_SLACK:
                raise ReadingRejected(
                    "future", f"{reading.kind} reading from {at.isoformat()} is in the future"
                )
            self._keep(reading.kind, values, at, now)
        except ReadingRejected:
            self.rejected[reading.kind] = self.rejected.get(reading.kind, 0) + 1
            raise
        return values

    def submit_simulated(self, reading: Reading, *, now: float, wall: datetime) -> None:
        """A simulated source's reading, made in this process (never one from outside: those
        are `submit`'s): its heart rate, speed and face kept as `submit` keeps a device's, with
        the same checks in the same order and the same counts, at `wall`, but without a pydantic
        model per kind (three a tick were a tenth of a headless run's tick, issue 32 item 6).
        A heart rate or speed out of range raises ReadingRejected; a face frame OpenFace would
        not trust is counted and dropped (a dropout: the face goes stale)."""
        kind = "heart_rate"
        try:
            # In bounds (which a NaN or an infinity is not): the values as the check gives them;
            # else the check itself, for its refusal.
            bpm = float(reading.heart_rate_bpm)
            values = {"bpm": bpm} if _HR_LOW <= bpm <= _HR_HIGH else _heart_values(bpm)
            if wall.tzinfo is None:
                raise ReadingRejected("bad_time", "a reading's time must carry a time zone")
            self._keep(kind, values, wall, now)
            kind = "speed"
            kmh = float(reading.speed_kmh)
            values = {"kmh": round(kmh, 3)} if _KMH_LOW <= kmh <= _KMH_HIGH else _speed_values(kmh)
            self._keep(kind, values, wall, now)
        except ReadingRejected:
            self.rejected[kind] = self.rejected.get(kind, 0) + 1
            raise
        face = reading.face
        if face is None:
            return
        try:
            values = _face_values(
                float(face.au12),
                float(face.au25),
                float(face.au26),
                float(face.confidence),
                bool(face.success),
            )
            self._keep("face", values, wall, now)
        except ReadingRejected:
            self.rejected["face"] = self.rejected.get("face", 0) + 1

    def _keep(self, kind: str, values: dict[str, float], at: datetime, now: float) -> None:
        """Keep a checked reading as its kind's latest, unless an older one than that."""
        previous = self.latest.get(kind)
        if previous is not None and at < previous.at:
            raise ReadingRejected(
                "out_of_order",
                f"{kind} reading from {at.isoformat()} is older than the last one "
                f"({previous.at.isoformat()})",
            )
        self.latest[kind] = Latest(values, at, now)
        self.accepted[kind] = self.accepted.get(kind, 0) + 1

    def fresh(self, kind: str, now: float) -> dict[str, float] | None:
        """The latest values of a kind, or None if none came or they are stale."""
        latest = self.latest.get(kind)
        if latest is None or now - latest.received > STALE_AFTER_S[kind]:
            return None
        return latest.values

    def status(self, now: float) -> dict[str, dict[str, object]]:
        """Per kind: age of the last reading, stale or not, counts (for the tablet)."""
        out: dict[str, dict[str, object]] = {}
        latest, accepted, rejected = self.latest, self.accepted, self.rejected
        for kind, limit in STALE_AFTER_S.items():
            last = latest.get(kind)
            age = None if last is None else round(now - last.received, 1)
            out[kind] = {
                "age_s": age,
                "stale": age is None or age > limit,
                "accepted": accepted.get(kind, 0),
                "rejected": rejected.get(kind, 0),
            }
        return out
