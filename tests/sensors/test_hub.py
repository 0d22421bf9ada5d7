"""The sensor hub: a device's reading through its model and checks, a simulated source's through
`submit_simulated`, the same bounds, counts and staleness either way (issue 32 item 6)."""

from __future__ import annotations

import contextlib
from datetime import UTC, datetime, timedelta

import pytest

from app.sensors.readings import FaceIn, HeartRateIn, ReadingRejected, SensorHub, SpeedIn
from app.sensors.simulated import FaceFrame, Reading

WALL = datetime(2026, 1, 5, 9, 0, tzinfo=UTC)
SMILING = FaceFrame(au12=2.5, au25=1.25, au26=0.75, confidence=0.9, success=True)
DROPPED = FaceFrame(au12=2.5, au25=1.25, au26=0.75, confidence=0.4, success=False)


def through_models(hub: SensorHub, reading: Reading, *, now: float, wall: datetime) -> None:
    """What the analyser did before submit_simulated: three models, the face's refusal kept."""
    hub.submit(HeartRateIn(kind="heart_rate", bpm=reading.heart_rate_bpm), now=now, wall=wall)
    hub.submit(SpeedIn(kind="speed", value=reading.speed_kmh), now=now, wall=wall)
    face = reading.face
    if face is not None:
        frame = FaceIn(
            kind="face",
            au12=face.au12,
            au25=face.au25,
            au26=face.au26,
            confidence=face.confidence,
            success=face.success,
        )
        with contextlib.suppress(ReadingRejected):
            hub.submit(frame, now=now, wall=wall)


def kept(hub: SensorHub) -> tuple[object, ...]:
    latest = {kind: (v.values, v.at, v.received) for kind, v in hub.latest.items()}
    return latest, hub.accepted, hub.rejected


class TestSimulatedReadings:
    def test_a_tick_is_kept_as_the_three_models_keep_it(self):
        fast, models = SensorHub(), SensorHub()
        ticks = [
            (0.5, Reading(97.5, 8.25, SMILING)),
            (1.0, Reading(98.1, 8.3, DROPPED)),
            (1.5, Reading(99.0, 8.35)),
        ]
        for now, reading in ticks:
            wall = WALL + timedelta(seconds=now)
            fast.submit_simulated(reading, now=now, wall=wall)
            through_models(models, reading, now=now, wall=wall)
            assert kept(fast) == kept(models)
        assert fast.latest["heart_rate"].values == {"bpm": 99.0}
        assert fast.latest["speed"].values == {"kmh": 8.35}
        # The smiling frame's values: AU12, and the mouth as the larger of AU25 and AU26
        assert fast.latest["face"].values == {"au12": 2.5, "mouth": 1.25}
        assert fast.accepted == {"heart_rate": 3, "speed": 3, "face": 1}
        assert fast.rejected == {"face": 1}

    def test_a_dropped_face_frame_is_counted_and_goes_stale_after_five_seconds(self):
        hub = SensorHub()
        hub.submit_simulated(Reading(97.5, 8.25, SMILING), now=0.0, wall=WALL)
        for n in range(1, 12):  # 5.5 s of dropped frames, at 2 Hz
            now = n * 0.5
            hub.submit_simulated(
                Reading(97.5, 8.25, DROPPED), now=now, wall=WALL + timedelta(seconds=now)
            )
        assert hub.rejected == {"face": 11}
        assert hub.fresh("face", 5.0) == {"au12": 2.5, "mouth": 1.25}  # 5 s old: still fresh
        assert hub.fresh("face", 5.5) is None  # STALE_AFTER_S["face"] is 5 s
        assert hub.fresh("heart_rate", 5.5) == {"bpm": 97.5}

    def test_a_heart_rate_out_of_bounds_is_refused_and_counted_and_keeps_nothing(self):
        hub = SensorHub()
        with pytest.raises(ReadingRejected, match="heart rate 300 bpm is outside 25-250 bpm"):
            hub.submit_simulated(Reading(300.0, 8.25, SMILING), now=0.5, wall=WALL)
        assert hub.rejected == {"heart_rate": 1}
        assert hub.latest == {} and hub.accepted == {}

    def test_a_speed_out_of_bounds_is_refused_after_the_heart_rate_is_kept(self):
        hub = SensorHub()
        with pytest.raises(ReadingRejected, match="speed 31 km/h is outside 0-30 km/h"):
            hub.submit_simulated(Reading(97.5, 31.0), now=0.5, wall=WALL)
        assert hub.accepted == {"heart_rate": 1} and hub.rejected == {"speed": 1}

    def test_one_older_than_a_device_reading_is_out_of_order(self):
        hub = SensorHub()
        ahead = WALL + timedelta(seconds=3)  # a device's clock 3 s ahead: within the slack
        hub.submit(HeartRateIn(kind="heart_rate", bpm=120.0, at=ahead), now=0.5, wall=WALL)
        with pytest.raises(ReadingRejected, match="older than the last one"):
            hub.submit_simulated(Reading(97.5, 8.25), now=1.0, wall=WALL + timedelta(seconds=1))
        assert hub.rejected == {"heart_rate": 1}
        assert hub.latest["heart_rate"].values == {"bpm": 120.0}

    def test_a_time_without_a_zone_is_refused(self):
        with pytest.raises(ReadingRejected, match="time zone"):
            SensorHub().submit_simulated(
                Reading(97.5, 8.25), now=0.5, wall=WALL.replace(tzinfo=None)
            )


class TestDeviceReadings:
    """Live input keeps its model and checks: submit_simulated is for this process's sources."""

    def test_a_300_bpm_reading_is_refused_with_its_bounds(self):
        hub = SensorHub()
        with pytest.raises(ReadingRejected) as refused:
            hub.submit(HeartRateIn(kind="heart_rate", bpm=300), now=0.5, wall=WALL)
        assert refused.value.code == "out_of_range"
        assert str(refused.value) == "heart rate 300 bpm is outside 25-250 bpm"
        assert hub.rejected == {"heart_rate": 1}

    def test_miles_per_hour_are_stored_in_kilometres_per_hour(self):
        values = SensorHub().submit(SpeedIn(kind="speed", value=5, unit="mph"), now=0.5, wall=WALL)
        assert values == {"kmh": 8.047}  # 5 x 1.609344 = 8.04672, to 3 places

    def test_a_reading_from_the_future_is_refused(self):
        with pytest.raises(ReadingRejected, match="in the future"):
            SensorHub().submit(
                HeartRateIn(kind="heart_rate", bpm=90, at=WALL + timedelta(seconds=6)),
                now=0.5,
                wall=WALL,
            )
