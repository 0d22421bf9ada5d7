"""The capacity curve's table and plot (issue 24), from reports shaped as `insitu bench` writes."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.bench import sweep

pytestmark = pytest.mark.slow  # `make test-fast` leaves it out; `make test` runs it


def report(sessions: int, tick99: float) -> dict:
    return {
        "sessions": sessions,
        "servers": 1,
        "tick_to_tablet_ms": {"p50": 5.0, "p99": tick99},
        "suggestion_to_tablet_ms": {"p50": 4.0, "p99": tick99 / 2},
        "cpu_per_session": 0.004,
        "mb_per_session": 0.09,
        "events_lost": 0,
    }


def test_the_table_has_a_row_per_size_in_order():
    lines = sweep.table([report(10, 20.0), report(100, 60.0)]).splitlines()
    assert lines[0].startswith("| sessions | processes | tick p50 (ms) | tick p99 (ms)")
    assert lines[2] == "| 10 | 1 | 5.0 | 20.0 | 4.0 | 10.0 | 0.004 | 0.09 | 0 | - | - | - | - |"
    assert lines[3].startswith("| 100 | 1 | 5.0 | 60.0 |")


def test_the_plot_is_written_as_a_png(tmp_path: Path):
    out = tmp_path / "sweep.png"
    sweep.plot([report(10, 20.0), report(50, 30.0), report(100, 60.0)], out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
