"""`insitu bench simulate`: what its hashes cover, and which runs it holds to which (issue 32
item 6). The child runs themselves are `insitu simulate`'s, tested with it."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest

from app.bench import simulate as bench


def write_results(out: Path, *, wall_s: float, payload: str) -> None:
    """A run's folder as `insitu simulate` leaves it: its summary and the three tables."""
    out.mkdir(parents=True)
    summary = {"seed": 7, "wall_s": wall_s, "database": str(out / "insitu.db"), "sessions": [{}]}
    (out / "summary.json").write_text(json.dumps(summary))
    db = sqlite3.connect(out / "insitu.db")
    db.execute("CREATE TABLE session_event (id INTEGER, type TEXT, payload TEXT)")
    db.execute("CREATE TABLE training_instance (id INTEGER, label TEXT)")
    db.execute(f"CREATE TABLE session ({bench.SESSION_COLUMNS}, created_at TEXT)")
    db.execute("INSERT INTO session_event VALUES (1, 'state', ?)", (payload,))
    db.execute("INSERT INTO training_instance VALUES (1, 'praise')")
    db.execute(
        "INSERT INTO session VALUES (1, 1, 1, 'supervised', 0, 1, 'completed', NULL, '{}', "
        "'c25k', NULL, ?)",
        (str(wall_s),),  # created_at is real time: left out
    )
    db.commit()
    db.close()


class TestDigest:
    def test_wall_time_paths_and_creation_times_are_left_out(self, tmp_path: Path):
        write_results(tmp_path / "a", wall_s=12.5, payload='{"features": [0.5]}')
        write_results(tmp_path / "b", wall_s=99.0, payload='{"features": [0.5]}')
        a, sessions = bench.digest(tmp_path / "a")
        assert bench.digest(tmp_path / "b") == (a, sessions)
        assert sessions == 1
        assert a["./session_event"].startswith("1 rows ")

    def test_one_float_of_one_event_changes_its_table_hash_only(self, tmp_path: Path):
        write_results(tmp_path / "a", wall_s=1.0, payload='{"features": [0.5]}')
        write_results(tmp_path / "b", wall_s=1.0, payload='{"features": [0.5000001]}')
        a, _ = bench.digest(tmp_path / "a")
        b, _ = bench.digest(tmp_path / "b")
        assert [k for k in a if a[k] != b[k]] == ["./session_event"]


def fake_runs(monkeypatch: pytest.MonkeyPatch, digests: dict[str, dict[str, str]]) -> None:
    """Child runs that take no time and give the digests named by the code they ran."""
    monkeypatch.setattr(bench, "extract", lambda commit, into: Path(commit))
    monkeypatch.setattr(
        bench,
        "run_once",
        lambda code, where, args, out: bench.Run(code, 4.0, 2.0, 2, digests[where.name]),
    )


class TestSameAs:
    def test_this_tree_is_held_to_the_same_as_commit_and_the_baseline_to_itself(
        self, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
    ):
        old, new = {"summary": "old"}, {"summary": "new"}
        fake_runs(monkeypatch, {"base": old, "tuned": new, "mine": new})
        runs = bench.main(baseline="base", simulate_args="", rounds=2, code="mine", same_as="tuned")
        said = capsys.readouterr().out
        assert len(runs) == 4  # the same-as run is not one of the timed
        assert (
            "this tree's results identical to tuned's (summaries, events, instances, sessions): "
            "yes; the baseline's runs among themselves: yes, to tuned's: NO" in said
        )

    def test_without_it_every_run_is_held_to_the_baseline(
        self, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
    ):
        fake_runs(monkeypatch, {"base": {"summary": "old"}, "mine": {"summary": "new"}})
        bench.main(baseline="base", simulate_args="", rounds=1, code="mine")
        said = capsys.readouterr().out
        assert "results identical (summaries, events, instances, sessions): NO" in said
        assert 'this tree: {"summary": "new"}' in said
