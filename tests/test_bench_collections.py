"""Issue 35: the bench reports the server's garbage collections in the run (app/bench/load.py)."""

from __future__ import annotations

import asyncio

from app.bench.collections import collected as _collected
from app.bench.collections import collections as _collections


def _figures(counts: tuple[int, int, int], seconds: tuple[float, float, float], longest: float):
    figures = {}
    for g in range(3):
        figures[f'insitu_gc_collections_total{{generation="{g}"}}'] = float(counts[g])
        figures[f'insitu_gc_pause_seconds_total{{generation="{g}"}}'] = seconds[g]
        figures[f'insitu_gc_pause_seconds_max{{generation="{g}"}}'] = longest if g == 2 else 0.0
    return figures


def test_the_run_counts_what_happened_between_its_two_readings():
    before = _figures((40, 8, 1), (0.020, 0.030, 0.080), 0.080)
    after = _figures((140, 28, 2), (0.070, 0.110, 0.170), 0.090)
    assert _collected(before, after) == {
        "young": {"count": 100, "ms": 50.0, "longest_ms": 0.0},
        "middle": {"count": 20, "ms": 80.0, "longest_ms": 0.0},
        "full": {"count": 1, "ms": 90.0, "longest_ms": 90.0},
    }


def test_servers_it_did_not_start_have_no_figures():
    assert asyncio.run(_collections(["http://127.0.0.1:1"], None)) is None
    assert _collected(None, {}) is None
