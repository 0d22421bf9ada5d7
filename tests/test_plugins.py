"""Plug-ins: a robot adapter and a learner a package registers as entry points are found by
name, and the shipped ones are registered the same way."""

from __future__ import annotations

from importlib.metadata import entry_points
from pathlib import Path

import pytest

from app.learning.knn import AdaptedKNN
from app.learning.registry import make_classifier
from app.realtime.hub import Hub
from app.robot.factory import robot_factory
from app.robot.mock import MockRobot
from app.settings import RobotSettings

PLUGIN = """
from app.learning.knn import AdaptedKNN
from app.robot.mock import MockRobot


class LabRobot(MockRobot):
    name = "labbot"


def make(settings, hub, behaviour):
    robot = LabRobot()
    return lambda session_id: robot


def learner(n_features, seed):
    knn = AdaptedKNN(n_features)
    knn.name = "lab-knn"
    return knn
"""


@pytest.fixture
def installed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A tiny installed distribution: a module and its dist-info with two entry points."""
    (tmp_path / "insitu_lab_plugin.py").write_text(PLUGIN)
    info = tmp_path / "insitu_lab_plugin-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: insitu-lab-plugin\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(
        "[insitu.robots]\nlabbot = insitu_lab_plugin:make\n\n"
        "[insitu.learners]\nlab-knn = insitu_lab_plugin:learner\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def test_the_shipped_robots_and_learners_are_entry_points():
    robots = {point.name: point.value for point in entry_points(group="insitu.robots")}
    assert robots == {
        "virtual": "app.robot.factory:virtual",
        "mock": "app.robot.factory:mock",
        "espeak": "app.robot.factory:espeak",
        "pepper": "app.robot.factory:pepper",
        "ros": "app.robot.factory:ros",
    }
    learners = {point.name for point in entry_points(group="insitu.learners")}
    assert learners == {"knn", "mlp", "timing", "tree"}


def test_a_robot_a_package_registers_is_chosen_by_its_name(installed: Path):
    robot = robot_factory(RobotSettings(kind="labbot"), Hub())(3)
    assert isinstance(robot, MockRobot) and robot.name == "labbot"


def test_an_unknown_robot_names_the_installed_ones(installed: Path):
    with pytest.raises(ValueError, match="no robot adapter 'hal'; installed: espeak, labbot, mock"):
        robot_factory(RobotSettings(kind="hal"), Hub())


def test_a_learner_a_package_registers_is_made_by_its_name(installed: Path):
    learner = make_classifier("lab-knn", n_features=3)
    assert isinstance(learner, AdaptedKNN) and learner.name == "lab-knn"
    assert make_classifier("knn", n_features=3).name == "knn"  # the shipped one is unchanged
    with pytest.raises(ValueError, match="unknown classifier 'svm'; known: knn, lab-knn, mlp"):
        make_classifier("svm", n_features=3)
