"""Replay: predict, then learn, over logged decisions; the live learner's agreement beside it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from app.research.replay import Logged, replay
from app.scenarios.c25k.state import C25K_SCHEMA

STATE = tuple([0.5] * len(C25K_SCHEMA.names))


def test_predict_then_learn_by_hand() -> None:
    decisions = [
        Logged("time", "positive", "expert_initiated", STATE),  # replay knows nothing yet
        Logged("time", "positive", "accepted", STATE),  # similarity 1, reward 1 > 0.8: agrees
        Logged("time", "positive", "not_now", STATE),  # it would still suggest: not quiet
        Logged("run", "neutral", "accepted", STATE),  # a task: trains style, not counted
    ]
    report = replay(decisions)
    assert report["decisions"] == 4
    assert report["expert_choices"] == 2
    assert report["live_agreement"] == 0.5  # accepted, not initiated
    assert report["replay_agreement"] == 0.5
    assert report["replay_quiet_when_not_now"] == 0.0
    # style: positive, positive, (no style example for not now), neutral; action: time x2, wait
    assert report["instances"] == {"style": 3, "action_type": 3}


def test_features_can_be_removed() -> None:
    report = replay(
        [Logged("time", "positive", "accepted", STATE)], without=["lip_pull", "mouth_open"]
    )
    assert report["features_removed"] == ["lip_pull", "mouth_open"]
    assert "lip_pull" not in report["features_used"] and len(report["features_used"]) == 18


def test_insitu_replay_over_a_simulated_study_without_the_face(tmp_path: Path) -> None:
    study = tmp_path / "study"
    simulate = ["simulate", "--participants", "2", "--sessions", "1", "--seed", "5"]
    subprocess.run(
        [sys.executable, "-m", "app.cli", *simulate, "--out", str(study)],
        check=True,
        capture_output=True,
        timeout=180,
    )
    out = tmp_path / "replay.json"
    database = f"sqlite+aiosqlite:///{study / 'insitu.db'}"
    command = ["replay", "--database", database, "--without", "lip_pull,mouth_open"]
    done = subprocess.run(
        [sys.executable, "-m", "app.cli", *command, "--json", str(out)],
        check=True,
        capture_output=True,
        text=True,
        timeout=180,
    )
    report = json.loads(out.read_text())
    assert report["decisions"] > 0 and report["expert_choices"] > 0
    assert 0 <= report["replay_agreement"] <= 1 and 0 <= report["live_agreement"] <= 1
    assert "decisions" in done.stderr  # the progress bar
    summary = json.loads((study / "summary.json").read_text())
    assert sum(report["instances"].values()) <= summary["training_instances"]
