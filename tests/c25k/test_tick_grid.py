"""Issue 35: live sessions tick on a shared 25 ms grid, so that the sessions of one slot share a
turn of the loop and a group commit; a simulated run keeps its own tick times."""

from __future__ import annotations

import pytest

from app.scenarios.c25k.runner import GRID_S, until_next


class TestTickGrid:
    def test_a_tick_that_took_3_ms_sleeps_to_the_grid_point_half_a_second_on(self):
        assert until_next(100.003, began=100.0, tick_s=0.5, grid_s=GRID_S) == pytest.approx(0.497)

    def test_a_session_that_started_off_the_grid_moves_to_its_nearest_point(self):
        # began 8.7 ms after a point: due at 100.5087, ticks at 100.5 instead
        wait = until_next(100.0097, began=100.0087, tick_s=0.5, grid_s=GRID_S)
        assert 100.0097 + wait == pytest.approx(100.5)

    def test_a_tick_20_ms_late_goes_to_the_next_point_not_back(self):
        wait = until_next(100.021, began=100.02, tick_s=0.5, grid_s=GRID_S)
        assert 100.021 + wait == pytest.approx(100.525)

    def test_sessions_ticking_at_different_moments_of_a_slot_wake_together(self):
        wakes = {
            round(now + until_next(now, began=now - 0.001, tick_s=0.5, grid_s=GRID_S), 9)
            for now in (7.001, 7.004, 7.009)
        }
        assert wakes == {7.5}

    def test_a_tick_later_than_a_whole_period_does_not_wait(self):
        assert until_next(101.2, began=100.0, tick_s=0.5, grid_s=GRID_S) <= GRID_S / 2

    def test_a_simulated_run_keeps_its_own_times(self):
        assert until_next(100.2, began=100.0137, tick_s=0.5, grid_s=None) == pytest.approx(0.3137)
