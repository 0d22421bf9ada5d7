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
    assert lines[2] == (
        "| 10 | 1 | 5.0 | 20.0 | 4.0 | 10.0 | 0.004 | 0.09 | 0 | - | - | - | - | - | - |"
    )
    assert lines[3].startswith("| 100 | 1 | 5.0 | 60.0 |")


def test_the_plot_is_written_as_a_png(tmp_path: Path):
    out = tmp_path / "sweep.png"
    sweep.plot([report(10, 20.0), report(50, 30.0), report(100, 60.0)], out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_size_that_cannot_run_keeps_the_rows_before_it(tmp_path: Path, monkeypatch):
    """Issue 35: a sweep to 500 that fails at 400 still writes 10-200, and says why 400 did not
    run; the sizes after it are not tried."""
    tried = []

    def run(*, sessions: int, **_: object) -> dict:
        tried.append(sessions)
        if sessions == 400:
            raise RuntimeError("auth: no answer within 180 s")
        return {**report(sessions, 10.0), "machine": {"load_1min": 3.5}, "sign_in_s": 1.25}

    monkeypatch.setattr(sweep.load, "run", run)
    rows = sweep.run(sizes=[10, 200, 400, 500], seconds=1, seed=0, out=tmp_path)
    assert tried == [10, 200, 400] and [r["sessions"] for r in rows] == [10, 200]
    lines = (tmp_path / "sweep.md").read_text().splitlines()
    assert len(lines) == 4 and lines[3].endswith("| 3.5 | 1.25 |")
    assert (
        "400 sessions: RuntimeError('auth: no answer within 180 s')"
        in (tmp_path / "sweep-failed.txt").read_text()
    )
    assert (tmp_path / "sweep.png").exists()
