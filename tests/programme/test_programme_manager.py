"""The programme manager: position in the run and task cues, from the week-1 schedule."""

from __future__ import annotations

from app.programme.manager import ProgrammeManager
from app.programme.plan import load_plan


def week_one() -> ProgrammeManager:
    return ProgrammeManager(list(load_plan()[0].segments), lead_s=15)


class TestProgrammeManager:
    def test_position_in_the_run(self):
        pm = week_one()
        assert pm.duration == 1800
        at = pm.position(310)  # warm-up 0-300, run 300-360
        assert (at.index, at.segment.kind, at.elapsed_in_segment) == (1, "run", 10)
        assert at.next_segment is not None and at.next_segment.kind == "walk"
        last = pm.position(1799)
        assert (last.segment.kind, last.next_segment) == ("cooldown", None)

    def test_cues_are_due_fifteen_seconds_before_each_segment_once(self):
        pm = week_one()
        assert [(c.action_type, c.due) for c in pm.due(0)] == [("walk", 0.0)]  # the warm-up
        assert pm.due(284) == []
        (run,) = pm.due(285)
        assert (run.action_type, run.seconds, run.index) == ("run", 60, 1)
        assert pm.due(285) == []
        # walk at 360 - 15, run at 450 - 15
        assert [(c.action_type, c.due) for c in pm.due(440)] == [("walk", 345.0), ("run", 435.0)]

    def test_the_cool_down_is_a_walk_and_the_run_finishes(self):
        pm = week_one()
        cues = pm.due(1800)
        assert cues[-1].action_type == "walk" and cues[-1].seconds == 300
        assert len(cues) == 18  # warm-up, 8 runs, 8 walks, cool-down
        assert pm.finished(1800) and not pm.finished(1799.5)
