"""The state analyser (paper 000, Section II.D): sensor readings in, the Table III state out.

It keeps what the sensors say now (heart rate, treadmill speed, facial action units; stale
readings count as missing), the participant's PRE answer, and the running speeds that fold
into the user record when the session ends.
"""

from __future__ import annotations

from dataclasses import replace
from datetime import datetime

from app.programme.manager import Position
from app.scenarios.c25k.records import RunningSpeed
from app.scenarios.c25k.state import Inputs, UserRecord, build_state, record_traits
from app.sensors.readings import FaceIn, HeartRateIn, SensorHub, SpeedIn
from app.sensors.simulated import SensorSource


class StateAnalyser:
    def __init__(self, *, record: UserRecord, sensors: SensorSource | None) -> None:
        self.record = record
        self.sensors = sensors  # simulated sensors or a simulated person, if no device posts
        self.hub = SensorHub()
        self.heart_rate: float | None = None
        self.speed_kmh: float | None = None
        self.face: dict[str, float] | None = None
        self.pre: str | None = None
        self.running = RunningSpeed()
        # The live record changes only with a run's sample: kept between (it was remade every
        # tick, issue 32 item 6), for the record and the count it was made from.
        self._live: tuple[UserRecord, int, UserRecord] | None = None
        self._traits: tuple[UserRecord, tuple[float | None, ...]] | None = None  # the same

    def read(self, now: float, *, wall: datetime, position: Position) -> None:
        """Take this tick's readings: simulated ones go through the same checks as a device's
        (`SensorHub.submit_simulated`: the same bounds and counts, without a model per kind)."""
        if self.sensors is not None:
            reading = self.sensors.read(
                now, kind=position.segment.kind, elapsed_in_segment=position.elapsed_in_segment
            )
            self.hub.submit_simulated(reading, now=now, wall=wall)
        heart = self.hub.fresh("heart_rate", now)
        speed = self.hub.fresh("speed", now)
        self.heart_rate = None if heart is None else heart["bpm"]
        self.speed_kmh = None if speed is None else speed["kmh"]
        self.face = self.hub.fresh("face", now)
        if position.segment.kind == "run" and self.speed_kmh is not None:
            self.running.add(self.speed_kmh)

    def submit(
        self, reading: HeartRateIn | SpeedIn | FaceIn, *, now: float, wall: datetime
    ) -> dict[str, float]:
        """A device's reading (validated; raises ReadingRejected); it counts from the next tick."""
        return self.hub.submit(reading, now=now, wall=wall)

    def live_record(self) -> UserRecord:
        """The user record with this session's running folded in: best and, at first, average."""
        if not self.running.count:
            return self.record
        live = self._live
        if live is not None and live[0] is self.record and live[1] == self.running.count:
            return live[2]
        best = self.running.top
        average = self.record.average_speed_kmh
        if average is None:
            average = self.running.mean
        previous_best = self.record.best_speed_kmh
        made = replace(
            self.record,
            average_speed_kmh=average,
            best_speed_kmh=best if previous_best is None else max(previous_best, best),
        )
        self._live = (self.record, self.running.count, made)
        return made

    def state(
        self,
        position: Position,
        *,
        session_elapsed_s: float,
        session_duration_s: float,
        programme_elapsed_s: float,
        programme_duration_s: float,
        since_last_action_s: float,
    ) -> tuple[float | None, ...]:
        """Table III's 20 features for this tick."""
        inputs = Inputs(
            segment_kind=position.segment.kind,
            session_elapsed_s=session_elapsed_s,
            session_duration_s=session_duration_s,
            programme_elapsed_s=programme_elapsed_s,
            programme_duration_s=programme_duration_s,
            segment_elapsed_s=position.elapsed_in_segment,
            segment_duration_s=position.segment.seconds,
            since_last_action_s=since_last_action_s,
            speed_kmh=self.speed_kmh,
            heart_rate_bpm=self.heart_rate,
            pre=self.pre,
            lip_pull_au=None if self.face is None else self.face["au12"],
            mouth_open_au=None if self.face is None else self.face["mouth"],
        )
        if self._traits is None or self._traits[0] is not self.record:
            self._traits = (self.record, record_traits(self.record))  # a live one's are these
        return build_state(inputs, self.live_record(), traits=self._traits[1])
