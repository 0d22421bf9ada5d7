"""The bench's floor (issue 35): the bare push's report, the multiples read against it, the
machine named. Nothing here is timed: the figures are made up and the arithmetic is checked."""

from __future__ import annotations

import json
import os
from datetime import datetime

import pytest

from app.bench import floor, load, sweep


def bare(p99: float | None, cpu: float = 0.001) -> dict:
    return {
        "latency_ms": {"p50": None if p99 is None else p99 / 3, "p99": p99, "count": 100},
        "cpu_per_session": cpu,
        "server_cpu_s": 1.0,
        "bytes": floor.STATE_BYTES,
        "seconds": 10.0,
        "pinned": True,
    }


def run_report(tick99: float, suggestion99: float) -> dict:
    return {
        "sessions": 100,
        "servers": 1,
        "tick_to_tablet_ms": {"p50": 2.0, "p99": tick99, "count": 6000},
        "suggestion_to_tablet_ms": {"p50": 2.5, "p99": suggestion99, "count": 290},
        "cpu_per_session": 0.004,
        "mb_per_session": 0.1,
        "events_lost": 0,
    }


class TestJudged:
    def test_the_lower_of_the_two_floors_counts(self):
        judged = floor.judged(run_report(12.0, 9.0), [bare(4.0), bare(2.5)])
        assert judged["floor"]["p99_ms"] == 2.5
        assert [r["latency_ms"]["p99"] for r in judged["floor"]["runs"]] == [4.0, 2.5]

    def test_each_p99_is_a_multiple_of_that_floor(self):
        judged = floor.judged(run_report(12.0, 9.0), [bare(4.0), bare(2.5)])
        # 12 / 2.5 = 4.8 and 9 / 2.5 = 3.6, not against the first floor (3.0 and 2.25)
        assert judged["p99_of_floor"] == {
            "tick_to_tablet_ms": 4.8,
            "suggestion_to_tablet_ms": 3.6,
        }

    def test_the_report_keeps_its_own_figures(self):
        judged = floor.judged(run_report(12.0, 9.0), [bare(4.0)])
        assert judged["tick_to_tablet_ms"]["p99"] == 12.0
        assert judged["events_lost"] == 0

    def test_without_a_floor_there_is_no_multiple(self):
        judged = floor.judged(run_report(12.0, 9.0), [])
        assert judged["floor"]["p99_ms"] is None
        assert judged["p99_of_floor"] == {
            "tick_to_tablet_ms": None,
            "suggestion_to_tablet_ms": None,
        }

    def test_a_floor_with_no_samples_does_not_count(self):
        judged = floor.judged(run_report(12.0, 9.0), [bare(None), bare(3.0)])
        assert judged["floor"]["p99_ms"] == 3.0
        assert judged["p99_of_floor"]["tick_to_tablet_ms"] == 4.0

    def test_the_judged_report_is_json(self):
        text = json.dumps(floor.judged(run_report(12.0, 9.0), [bare(4.0), bare(2.5)]))
        assert json.loads(text)["floor"]["p99_ms"] == 2.5

    def test_the_verdict_line_names_the_multiple(self):
        lines = load.verdict(floor.judged(run_report(12.0, 9.0), [bare(4.0), bare(2.5)]))
        assert "floor p99 2.5 ms (the lower of 2)" in lines
        assert "tick -> tablet p99 12.0 ms = 4.8x the floor" in lines
        assert "suggestion -> tablet p99 9.0 ms = 3.6x the floor" in lines


class TestMachine:
    def test_it_names_the_cores_and_the_load(self):
        where = floor.machine()
        assert where["cores"] == os.cpu_count()
        assert where["usable_cores"] == len(os.sched_getaffinity(0))
        assert where["load_1min"] >= 0

    @pytest.mark.skipif(not os.path.exists("/proc/cpuinfo"), reason="Linux names its CPU there")
    def test_it_names_the_cpu_model_as_linux_does(self):
        with open("/proc/cpuinfo") as info:
            named = next(line for line in info if line.startswith("model name"))
        assert floor.machine()["cpu_model"] == named.split(":", 1)[1].strip()


class TestMessage:
    @pytest.mark.parametrize("size", [200, floor.STATE_BYTES, 4000])
    def test_it_is_as_long_as_asked(self, size: int):
        assert len(floor.message(7, size)) == size

    def test_it_is_an_event_with_its_time(self):
        pushed = json.loads(floor.message(7, 500))
        assert pushed["type"] == "event" and pushed["seq"] == 7
        assert datetime.fromisoformat(pushed["event"]["at"]).tzinfo is not None


class TestSweepColumns:
    def test_the_floor_sits_beside_each_size(self):
        rows = [
            floor.judged({**run_report(12.0, 9.0), "sessions": 10}, [bare(4.0, 0.002), bare(2.5)])
        ]
        header, _, line = sweep.table(rows).splitlines()
        assert header.endswith(
            "| floor p99 (ms) | floor CPU per session (core) | tick p99 / floor"
            " | suggestion p99 / floor | load | sign-in (s) |"
        )
        # the lower floor, the lower floor CPU, 12 / 2.5 and 9 / 2.5 (no load or sign-in given)
        assert line.endswith("| 2.5 | 0.001 | 4.8 | 3.6 | - | - |")

    def test_a_run_without_a_floor_shows_dashes(self):
        line = sweep.table([run_report(12.0, 9.0)]).splitlines()[2]
        assert line.endswith("| - | - | - | - | - | - |")


@pytest.mark.slow
def test_the_bare_push_reaches_its_sockets(tmp_path):
    """A real floor server (a subprocess) and two sockets for a second: every sample is a
    state-sized message that arrived; at 2 Hz that is 2-3 per socket."""
    report = floor.run(sockets=2, seconds=1.0, size=600, pin=False)
    assert 2 <= report["latency_ms"]["count"] <= 8
    assert report["latency_ms"]["p99"] >= 0
    assert report["bytes"] == 600 and report["pinned"] is False
    assert report["cpu_per_session"] >= 0
