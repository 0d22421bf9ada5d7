"""The dynamic user record after each run, worked by hand."""

from __future__ import annotations

import pytest

from app.participants.record import DynamicRecord, after_run

NEW = DynamicRecord(
    time_on_programme_s=0.0, average_speed_kmh=None, best_speed_kmh=None, runs_completed=0
)


class TestAfterRun:
    def test_the_first_run_sets_average_and_best(self):
        record = after_run(NEW, seconds=1800, mean_speed_kmh=7.0, top_speed_kmh=9.0)
        assert record == DynamicRecord(1800.0, 7.0, 9.0, 1)

    def test_the_average_is_weighted_by_time_on_programme(self):
        # 1800 s at 7 km/h then 600 s at 11 km/h: (7*1800 + 11*600) / 2400 = 19200/2400 = 8.0.
        first = after_run(NEW, seconds=1800, mean_speed_kmh=7.0, top_speed_kmh=9.0)
        second = after_run(first, seconds=600, mean_speed_kmh=11.0, top_speed_kmh=12.5)
        assert second.time_on_programme_s == 2400
        assert second.average_speed_kmh == pytest.approx(8.0)
        assert second.best_speed_kmh == 12.5
        assert second.runs_completed == 2

    def test_the_personal_best_never_falls(self):
        first = after_run(NEW, seconds=1800, mean_speed_kmh=8.0, top_speed_kmh=12.0)
        slower = after_run(first, seconds=1800, mean_speed_kmh=6.0, top_speed_kmh=7.0)
        assert slower.best_speed_kmh == 12.0

    @pytest.mark.parametrize(
        ("seconds", "mean", "top"), [(0, 7.0, 8.0), (-5, 7.0, 8.0), (60, 9.0, 8.0), (60, -1.0, 8.0)]
    )
    def test_impossible_runs_are_refused(self, seconds, mean, top):
        with pytest.raises(ValueError):
            after_run(NEW, seconds=seconds, mean_speed_kmh=mean, top_speed_kmh=top)
