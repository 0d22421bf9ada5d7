"""The Couch-to-5K plan as data: expand `seeds/c25k_programme.json` into timed segments."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from app.settings import ROOT

PLAN_FILE = ROOT / "seeds" / "c25k_programme.json"
RUNS_PER_WEEK = 3


@dataclass(frozen=True, slots=True)
class Segment:
    kind: str  # warmup | walk | run | cooldown
    seconds: int


@dataclass(frozen=True, slots=True)
class PlannedRun:
    week: int
    run: int
    position: int
    segments: tuple[Segment, ...]


def _seconds(minutes: float) -> int:
    seconds = minutes * 60
    if seconds <= 0 or seconds != int(seconds):
        raise ValueError(
            f"a segment must last a whole, positive number of seconds, not {minutes} min"
        )
    return int(seconds)


def _expand(items: list[Any]) -> list[Segment]:
    segments: list[Segment] = []
    for item in items:
        if isinstance(item, dict):
            segments.extend(_expand(item["of"]) * int(item["repeat"]))
        else:
            kind, minutes = item
            if kind not in ("run", "walk"):
                raise ValueError(f"a main set holds runs and walks, not {kind!r}")
            segments.append(Segment(kind, _seconds(minutes)))
    return segments


def load_plan(path: Path = PLAN_FILE) -> list[PlannedRun]:
    """Every run of the plan in programme order, warm-up and cool-down included."""
    data = json.loads(path.read_text())
    warmup = Segment("warmup", _seconds(data["warmup_minutes"]))
    cooldown = Segment("cooldown", _seconds(data["cooldown_minutes"]))
    runs: list[PlannedRun] = []
    for week in data["weeks"]:
        main_sets = week.get("runs") or [week["main_set"]] * RUNS_PER_WEEK
        if len(main_sets) != RUNS_PER_WEEK:
            raise ValueError(f"week {week['week']} has {len(main_sets)} runs, not {RUNS_PER_WEEK}")
        for number, main_set in enumerate(main_sets, start=1):
            segments = (warmup, *_expand(main_set), cooldown)
            runs.append(PlannedRun(week["week"], number, len(runs) + 1, segments))
    return runs
