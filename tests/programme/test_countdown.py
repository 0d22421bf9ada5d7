"""Issue 23, item 3: "Three, two, one, run" was said with the cue, 9 to 15 s early. The countdown
is a word a second, and its last word falls on the change of segment."""

from __future__ import annotations

from app.programme.manager import ProgrammeManager
from app.programme.plan import load_plan


def week_one() -> ProgrammeManager:
    return ProgrammeManager(list(load_plan()[0].segments), lead_s=15)


def test_the_last_word_lands_on_the_boundary() -> None:
    pm = week_one()
    # The warm-up is 0-300 s and the first run 300-360 s: "Three" at 297 s, "run!" at 300 s.
    assert pm.counting(296.5) == []
    assert [(w.said, w.at) for w in pm.counting(297)] == [("Three", 297)]
    assert [(w.said, w.at) for w in pm.counting(299.5)] == [("two", 298), ("one", 299)]
    (go,) = pm.counting(300)
    assert (go.said, go.shown, go.at) == ("run!", "Three, two, one, run!", 300)
    assert pm.position(go.at).segment.kind == "run"  # said as the run begins, not before
    assert pm.counting(300) == []  # each word once


def test_the_kiosk_sees_the_countdown_grow_and_a_walk_counted_into_too() -> None:
    pm = week_one()
    pm.counting(356)  # the run ends at 360 s: the walk's countdown starts at 357 s
    shown = [w.shown for w in pm.counting(360)]
    assert shown == ["Three…", "Three, two…", "Three, two, one…", "Three, two, one, walk!"]


def test_every_change_of_segment_is_counted_into_and_the_end_is_not() -> None:
    pm = week_one()
    words = pm.counting(pm.duration)
    # 18 segments (warm-up, 8 runs, 8 walks, cool-down): 17 changes of 4 words each.
    assert len(pm.segments) == 18
    assert len(words) == 17 * 4
    assert words[-1].said == "walk!" and words[-1].at == 1500  # into the cool-down, 300 s left
