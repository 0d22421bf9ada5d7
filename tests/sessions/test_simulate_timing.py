"""Issue 16 on a small simulated run: the timing learner beats the paper's on *when*."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.sessions.models import Condition
from app.simulation.compare import compare
from app.simulation.run import run


@pytest.mark.parametrize("expert", ["cheerleader"])
def test_the_timing_learner_acts_nearer_the_experts_moments_than_knn(tmp_path: Path, expert):
    # One person, two supervised sessions then one alone: a few seconds per learner.
    rows, text = compare(
        ["knn", "timing"],
        out=tmp_path,
        run=run,
        participants_n=1,
        sessions=2,
        condition=Condition.SUPERVISED,
        seed=0,
        autonomous=1,
        expert_name=expert,
        quiet=True,
    )
    knn, timing = rows
    assert "| timing |" in text and "| knn |" in text
    assert (tmp_path / "timing" / "summary.json").exists()
    # Closer to the expert's own moments, and closer to the expert's rate.
    assert timing["within_10_s"] > knn["within_10_s"] + 0.2
    assert abs(timing["rate_ratio"] - 1) < abs(knn["rate_ratio"] - 1)
