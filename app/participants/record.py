"""The dynamic user record, updated after every run (paper 000, Section II.D.2)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class DynamicRecord:
    time_on_programme_s: float
    average_speed_kmh: float | None
    best_speed_kmh: float | None
    runs_completed: int


def after_run(
    record: DynamicRecord, *, seconds: float, mean_speed_kmh: float, top_speed_kmh: float
) -> DynamicRecord:
    """The record once a run of `seconds` at `mean_speed_kmh` (peak `top_speed_kmh`) is done.

    The average is weighted by time on the programme, so a 30-minute run counts six times a
    5-minute one; the personal best only rises.
    """
    if seconds <= 0:
        raise ValueError(f"a run lasts a positive time, not {seconds} s")
    if not 0 <= mean_speed_kmh <= top_speed_kmh:
        raise ValueError(f"mean speed {mean_speed_kmh} must lie in [0, top speed {top_speed_kmh}]")
    total = record.time_on_programme_s + seconds
    if record.average_speed_kmh is None:
        average = mean_speed_kmh
    else:
        average = (
            record.average_speed_kmh * record.time_on_programme_s + mean_speed_kmh * seconds
        ) / total
    best = (
        top_speed_kmh
        if record.best_speed_kmh is None
        else max(record.best_speed_kmh, top_speed_kmh)
    )
    return DynamicRecord(total, average, best, record.runs_completed + 1)
