"""`make test`'s last lines (tests/tally.py): each phase's counts, then their sum, and a failed
or missing phase fails it."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests import tally


def junit(path: Path, *, tests: int, failures: int, errors: int, skipped: int) -> Path:
    """A report shaped as pytest's --junitxml writes it."""
    path.write_text(
        '<?xml version="1.0" encoding="utf-8"?><testsuites name="pytest tests">'
        f'<testsuite name="pytest" errors="{errors}" failures="{failures}"'
        f' skipped="{skipped}" tests="{tests}" time="1.0"/></testsuites>'
    )
    return path


def test_the_phases_add_up(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    workers = junit(tmp_path / "workers.xml", tests=100, failures=0, errors=0, skipped=3)
    alone = junit(tmp_path / "alone.xml", tests=10, failures=0, errors=0, skipped=1)
    assert tally.main([str(workers), str(alone)]) == 0
    # 100 - 3 and 10 - 1 passed: 97 + 9
    assert capsys.readouterr().out.splitlines() == [
        "workers: 97 passed, 0 failed, 3 skipped",
        "alone: 9 passed, 0 failed, 1 skipped",
        "total: 106 passed, 0 failed, 4 skipped",
    ]


def test_a_failure_or_an_error_in_either_phase_fails_it(tmp_path: Path, capsys):
    workers = junit(tmp_path / "workers.xml", tests=100, failures=0, errors=0, skipped=0)
    alone = junit(tmp_path / "alone.xml", tests=10, failures=1, errors=1, skipped=0)
    assert tally.main([str(workers), str(alone)]) == 1
    assert capsys.readouterr().out.splitlines()[-1] == "total: 108 passed, 2 failed, 0 skipped"


def test_a_phase_that_wrote_no_report_fails_it(tmp_path: Path, capsys):
    workers = junit(tmp_path / "workers.xml", tests=5, failures=0, errors=0, skipped=0)
    assert tally.main([str(workers), str(tmp_path / "alone.xml")]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[1] == "alone: no report (its pytest stopped before running its tests)"
    assert out[2] == "total: 5 passed, 0 failed, 0 skipped"
