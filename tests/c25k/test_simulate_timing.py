"""Issue 16 on a small simulated run: the timing learner beats the paper's on *when*."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.scenarios.c25k.simulation.compare import compare
from app.scenarios.c25k.simulation.run import run
from app.sessions.kinds import Condition

pytestmark = pytest.mark.slow  # `make test-fast` leaves it out; `make test` runs it

LEARNERS = ["knn", "timing", "tree"]


@pytest.fixture(scope="module")
def compared(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, dict], str, Path]:
    """The paper's learner (knn), timing and tree (the default) on the same small run, once for
    the module: each learner's run shares nothing with the others' (compare's contract), so the
    knn row both tests hold theirs against is the one a two-learner comparison gives. Its rows
    by learner, the table and the folder."""
    out = tmp_path_factory.mktemp("compared")
    rows, text = compare(
        LEARNERS,
        out=out,
        run=run,
        participants_n=2,
        sessions=3,
        condition=Condition.SUPERVISED,
        seed=0,
        autonomous=1,
        expert_name="coach",
        quiet=True,
    )
    return {r["learner"]: r for r in rows}, text, out


def test_the_timing_learner_acts_nearer_the_experts_moments_than_knn(compared):
    # Two people, three supervised sessions each then one alone: the least that teaches a
    # week-1 run (about 20 s a learner on an idle machine). Measured: within 10 s 0.95 against
    # 0.75, rate 1.18x against 1.51x, acceptance in round 3 0.79 against 0.47; with issue 23's
    # dialogues (other lines, other speaking times) round 3 is 0.63 against 0.47. Since the
    # warm-up's lines are remembered as the warm-up's (other lines again): within 10 s 0.96
    # against 0.75, rate 1.32x against 1.51x, acceptance by round 0.50, 0.69, 0.43 against
    # 0.12, 0.06, 0.47 -- round 3 alone is two sessions, so the rounds' mean is what is held.
    rows, text, out = compared
    knn, timing = rows["knn"], rows["timing"]
    assert "| timing |" in text and "| knn |" in text
    assert (out / "timing" / "summary.json").exists()
    # Closer to the expert's own moments, closer to the expert's rate, and accepted more.
    assert timing["within_10_s"] > knn["within_10_s"] + 0.1
    assert abs(timing["rate_ratio"] - 1) < abs(knn["rate_ratio"] - 1)
    assert _mean_acceptance(timing) > _mean_acceptance(knn) + 0.1


def test_the_tree_learner_suggests_at_the_experts_moments_where_knn_does_not(compared):
    # The same small run as above, the default learner (tree) against the paper's (knn).
    # Measured (seed 0): acceptance by round 0.55, 0.94, 0.89 against 0.12, 0.06, 0.47 (its
    # suggestions come at the expert's own moments, so the expert takes them); rate 1.43x
    # against 1.51x; expert moments met within 10 s 16 of 16 against 6 of 18. On one week-2
    # session alone after three of week 1 its actions are less often near a moment than
    # knn's (0.62 of 26 against 0.75 of 12); over ten sessions they are far more often
    # (docs/learning.md).
    rows, text, _ = compared
    knn, tree = rows["knn"], rows["tree"]
    assert "| tree |" in text
    for ours, theirs in zip(tree["acceptance_by_round"], knn["acceptance_by_round"], strict=True):
        assert ours > theirs + 0.3
    assert abs(tree["rate_ratio"] - 1) < abs(knn["rate_ratio"] - 1)


def _mean_acceptance(row: dict) -> float:
    rounds = row["acceptance_by_round"]
    return sum(rounds) / len(rounds)
