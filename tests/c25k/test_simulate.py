"""`insitu simulate`: headless sessions, the server's schema, and the same result for a seed."""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from app import migrate

pytestmark = pytest.mark.slow  # `make test-fast` leaves it out; `make test` runs it


def simulate(out: Path, *, seed: int, condition: str = "supervised") -> dict:
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "app.cli",
            "simulate",
            "--participants",
            "2",
            "--sessions",
            "1",
            "--condition",
            condition,
            "--seed",
            str(seed),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    return json.loads((out / "summary.json").read_text())


def comparable(report: dict) -> dict:
    return {k: v for k, v in report.items() if k not in ("wall_s", "database")}


@pytest.fixture(scope="module")
def seed_one(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    """A supervised run of seed 1, made once: the run the schema test reads and the one the
    same-seed test runs again. Its summary and its folder."""
    out = tmp_path_factory.mktemp("seed-1")
    return simulate(out, seed=1), out


class TestSimulate:
    def test_the_same_seed_gives_the_same_run(self, seed_one: tuple[dict, Path], tmp_path: Path):
        first, _ = seed_one
        again = simulate(tmp_path / "b", seed=1)
        other = simulate(tmp_path / "c", seed=4)
        assert comparable(first) == comparable(again)
        assert comparable(first) != comparable(other)

    def test_a_supervised_run_teaches_and_writes_the_servers_schema(
        self, seed_one: tuple[dict, Path]
    ):
        report, out = seed_one
        assert [s["elapsed_s"] for s in report["sessions"]] == [1800.0, 1800.0]
        assert report["training_instances"] > 0
        first = report["sessions"][0]
        assert first["outcomes"]["initiated"] > 0
        assert first["user_record"]["runs_completed"] == 1
        database = out / "insitu.db"
        migrate.check(f"sqlite+aiosqlite:///{database}")  # the schema the server uses
        with sqlite3.connect(database) as db:
            events = db.execute("select count(*) from session_event").fetchone()[0]
            instances = db.execute("select count(*) from training_instance").fetchone()[0]
        assert events > 2 * 3600  # two sessions of 2 Hz state, and what happened in them
        assert instances == report["training_instances"]

    def test_a_heuristic_run_learns_nothing(self, tmp_path: Path):
        report = simulate(tmp_path, seed=1, condition="heuristic")
        assert report["training_instances"] == 0
        outcomes = report["sessions"][0]["outcomes"]
        assert set(outcomes) == {"heuristic", "scheduled"}  # its rules, and the runs and walks
        assert outcomes["scheduled"] == 18  # week 1: warm-up, 8 runs, 8 walks, cool-down
