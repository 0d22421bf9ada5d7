"""The `insitu` command as a real process: serve migrates, seeds once and answers; staff add."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager

import httpx
import pytest

from tests.conftest import TEST_SECRET


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _env(database_url: str) -> dict[str, str]:
    return {
        **os.environ,
        "APP_DATABASE_URL": database_url,
        "APP_ENVIRONMENT": "development",
        "APP_AUTH__SECRET_KEY": TEST_SECRET,
    }


def insitu(*args: str, database_url: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "app.cli", *args],
        env=_env(database_url),
        capture_output=True,
        text=True,
        timeout=60,
    )


@contextmanager
def serving(database_url: str) -> Iterator[tuple[str, list[str]]]:
    """`insitu serve` on a free port until the block ends; yields its URL and its output."""
    port = _free_port()
    process = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "serve", "--port", str(port)],
        env=_env(database_url),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    base = f"http://127.0.0.1:{port}"
    lines: list[str] = []
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                if httpx.get(f"{base}/healthz", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if process.poll() is not None or time.monotonic() > deadline:
                # One still starting is killed first: reading its output waited for ever (a
                # server stuck after seeding, never listening, held a CI run for 27 minutes).
                process.kill()
                said = process.communicate(timeout=20)[0]
                raise AssertionError(f"insitu serve did not come up:\n{said}")
            time.sleep(0.2)
        yield base, lines
    finally:
        process.send_signal(signal.SIGINT)
        output, _ = process.communicate(timeout=20)
        lines.extend(output.splitlines())


class TestServe:
    def test_serve_migrates_seeds_once_and_serves_health_and_programme(
        self, empty_database_url: str
    ):
        with serving(empty_database_url) as (base, output):
            health = httpx.get(f"{base}/healthz").json()
            programme = httpx.get(f"{base}/api/programme").json()
        assert health["status"] == "ok"
        assert len(programme) == 27
        assert any("seeded an empty database: 27 programme runs" in line for line in output)
        assert any(f"{base.replace('127.0.0.1', 'localhost')}/healthz" in line for line in output)

        with serving(empty_database_url) as (base, output):
            assert len(httpx.get(f"{base}/api/programme").json()) == 27
        assert not any("seeded" in line for line in output)


class TestStaffAdd:
    def test_staff_add_creates_an_account_that_can_sign_in(self, empty_database_url: str):
        made = insitu(
            "staff", "add", "--role", "researcher", "--email", "R@Lab.org", "--password",
            "a-long-password", database_url=empty_database_url,
        )  # fmt: skip
        assert made.returncode == 0, made.stderr
        assert "created researcher r@lab.org" in made.stdout

        again = insitu(
            "staff", "add", "--role", "admin", "--email", "r@lab.org", "--password",
            "another-password", database_url=empty_database_url,
        )  # fmt: skip
        assert again.returncode == 2
        assert "already exists" in again.stderr

        with serving(empty_database_url) as (base, _):
            answer = httpx.post(
                f"{base}/api/auth/login",
                data={"username": "r@lab.org", "password": "a-long-password"},
            )
        assert answer.status_code == 200
        assert answer.json()["token_type"] == "bearer"

    def test_a_short_password_or_bad_role_is_refused(self, empty_database_url: str):
        short = insitu(
            "staff", "add", "--role", "admin", "--email", "a@b.c", "--password", "short",
            database_url=empty_database_url,
        )  # fmt: skip
        assert short.returncode == 2
        assert "at least 8 characters" in short.stderr
        role = insitu(
            "staff", "add", "--role", "janitor", "--email", "a@b.c", "--password", "longenough",
            database_url=empty_database_url,
        )  # fmt: skip
        assert role.returncode == 2
        assert "invalid choice" in role.stderr


def test_tutor_simulate_writes_its_report(tmp_path) -> None:
    out = tmp_path / "tutor.json"
    command = ["tutor", "simulate", "--seeds", "4", "--puzzles", "3", "--level", "easy"]
    done = subprocess.run(
        [sys.executable, "-m", "app.cli", *command, "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    report = json.loads(out.read_text())
    assert json.loads(done.stdout) == report
    assert report["seeds"] == 4 and report["interaction_puzzles"] == 3
    assert report["random"]["exp3_rounds"] == 0
    assert report["personalised"]["exp3_rounds"] > 0
    assert len(report["personalised"]["p_best_by_puzzle"]) == 3
    assert "simulated people" in done.stderr


def test_companion_simulate_writes_its_report(tmp_path) -> None:
    out = tmp_path / "companion.json"
    command = ["companion", "simulate", "--users", "3", "--sessions", "2"]
    done = subprocess.run(
        [sys.executable, "-m", "app.cli", *command, "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    report = json.loads(out.read_text())
    assert json.loads(done.stdout) == report
    assert report["users"] == {"explicit": 3, "implicit": 3, "combined": 3}
    for condition in report["pooled"].values():
        assert 0 <= condition["all"]["rmse"] <= 5
        assert -1 <= condition["all"]["spearman"] <= 1


@pytest.mark.slow  # a benchmark process: `make test-fast` leaves it out
def test_bench_server_measures_real_sessions_over_websockets(tmp_path) -> None:
    out = tmp_path / "bench.json"
    command = ["bench", "--sessions", "2", "--seconds", "4", "--floor-seconds", "1.5"]
    done = subprocess.run(
        [sys.executable, "-m", "app.cli", *command, "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=180,
        check=True,
    )
    report = json.loads(out.read_text())
    assert report["sessions"] == 2
    for figure in ("sensor_to_tablet_ms", "suggestion_to_tablet_ms", "tick_to_tablet_ms"):
        assert set(report[figure]) == {"p50", "p99", "count"}
    # two sessions, 4 s at 2 Hz: each tablet saw states, and every reading's state arrived
    assert report["tick_to_tablet_ms"]["count"] >= 2 * 6
    assert report["sensor_to_tablet_ms"]["count"] >= 2 * 4
    assert 0 <= report["sensor_to_tablet_ms"]["p50"] <= report["sensor_to_tablet_ms"]["p99"]
    assert report["events_lost"] == 0 and report["events_received"] > 0
    assert report["mb_per_session"] >= 0
    assert report["learner"]["decision_ms"]["count"] == 200
    assert json.loads(done.stdout) == report
    # the server had a core of its own where there are two (issue 24)
    assert report["pinned"] is (len(os.sched_getaffinity(0)) >= 2)
    # the floor ran before and after, to as many sockets; the multiples are read off the lower
    # (issue 35)
    runs = report["floor"]["runs"]
    assert len(runs) == 2 and all(r["latency_ms"]["count"] >= 2 for r in runs)
    assert report["floor"]["p99_ms"] == min(r["latency_ms"]["p99"] for r in runs)
    tick99 = report["tick_to_tablet_ms"]["p99"]
    assert report["p99_of_floor"]["tick_to_tablet_ms"] == round(
        tick99 / report["floor"]["p99_ms"], 1
    )
    assert report["machine"]["cores"] == os.cpu_count()


@pytest.mark.slow  # two server processes and Redis: `make test-fast` leaves it out
def test_bench_sweep_on_two_processes_relays_every_tablet_and_loses_nothing(tmp_path) -> None:
    """Issue 24's scaled-out curve: each session's tablet on the other process, its commands
    relayed over Redis to the process running the session."""
    out = tmp_path / "sweep"
    command = ["bench", "--sweep", "2,4", "--seconds", "3", "--processes", "2", "--out", str(out)]
    done = subprocess.run(
        [sys.executable, "-m", "app.cli", *command],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    rows = json.loads((out / "sweep-2.json").read_text())
    assert [(r["sessions"], r["servers"]) for r in rows] == [(2, 2), (4, 2)]
    for row in rows:
        assert row["events_lost"] == 0 and row["events_received"] > 0
        assert row["command_errors"] == 0
        assert row["tick_to_tablet_ms"]["count"] >= row["sessions"] * 4
        assert row["cpu_per_session"] > 0  # both processes' CPU, measured from /proc
    assert (out / "sweep-2.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "| 4 | 2 |" in done.stdout


@pytest.mark.slow  # a benchmark process: `make test-fast` leaves it out
def test_bench_export_streams_every_row_and_samples_memory() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "app.cli", "bench", "export", "--events", "3000"],
        capture_output=True,
        text=True,
        timeout=180,
        check=True,
    )
    report = json.loads(done.stdout)
    for fmt in ("csv", "jsonl"):
        assert report[fmt]["rows"] == 3000
        assert report[fmt]["server_rss_mb_peak"] >= report[fmt]["server_rss_mb_before"] > 0
