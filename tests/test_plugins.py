"""Plug-ins: a robot adapter and a learner a package registers as entry points are found by
name, and the shipped ones are registered the same way."""

from __future__ import annotations

from importlib.metadata import entry_points
from pathlib import Path

import pytest

from app.learning.knn import AdaptedKNN
from app.learning.registry import LearnerContractError, make_classifier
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


class Waiter(AdaptedKNN):
    # Suggests `wait` once it has heard one: a label no learner may suggest.

    name = "waiter"

    def suggest(self, state):
        return "wait" if "wait" in self.labels else super().suggest(state)


def waiter(n_features, seed):
    return Waiter(n_features)


class Broken(AdaptedKNN):
    name = "broken"

    def explain(self, state):
        raise ZeroDivisionError("the lab's learner divides by nothing")


def broken(n_features, seed):
    return Broken(n_features)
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
        "waiter = insitu_lab_plugin:waiter\nbroken = insitu_lab_plugin:broken\n"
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
    assert (
        isinstance(learner.inner, AdaptedKNN) and learner.name == "lab-knn"
    )  # held to the contract
    assert make_classifier("knn", n_features=3).name == "knn"  # the shipped one is unchanged
    with pytest.raises(
        ValueError, match="unknown classifier 'svm'; known: broken, knn, lab-knn, mlp"
    ):
        make_classifier("svm", n_features=3)


class TestPluginLearnersEverywhere:
    """Issue 32, item 5: a plug-in learner is accepted wherever a learner is named."""

    def test_the_command_line_takes_a_plugin_for_simulate_and_replay(self, installed: Path):
        from app.cli import parser

        assert parser().parse_args(["simulate", "--learner", "lab-knn"]).learner == "lab-knn"
        assert parser().parse_args(["replay", "--learner", "lab-knn"]).learner == "lab-knn"

    def test_the_command_line_names_the_learners_it_knows(
        self, installed: Path, capsys: pytest.CaptureFixture[str]
    ):
        from app.cli import parser

        with pytest.raises(SystemExit):
            parser().parse_args(["simulate", "--learner", "svm"])
        assert "unknown classifier 'svm'; known: broken, knn, lab-knn" in capsys.readouterr().err

    def test_compare_takes_a_plugin_and_refuses_an_unknown_one(
        self, installed: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
    ):
        from app.cli import main

        out = str(tmp_path)
        assert main(["simulate", "--compare", "lab-knn,svm", "--out", out]) == 2
        err = capsys.readouterr().err
        assert "unknown learners svm; known: broken, knn, lab-knn" in err and "expert" in err

    def test_the_setting_takes_a_plugin(self, installed: Path, monkeypatch: pytest.MonkeyPatch):
        from app.learning.dual import DualLearner
        from app.scenarios.c25k.actions import C25K_ACTIONS
        from app.scenarios.c25k.state import C25K_SCHEMA
        from app.settings import Settings

        monkeypatch.setenv("APP_SESSION__CLASSIFIER", "lab-knn")
        chosen = Settings().session.classifier
        learner = DualLearner(C25K_ACTIONS, C25K_SCHEMA, classifier=chosen)
        assert learner.action_type.name == "lab-knn" and learner.style.name == "lab-knn"

    def test_the_research_replay_takes_a_plugin_and_refuses_an_unknown_one(self, installed: Path):
        from pydantic import ValidationError

        from app.research.analyses import ReplayRequest

        assert ReplayRequest(learner="lab-knn").learner == "lab-knn"
        assert ReplayRequest().learner == "tree"
        with pytest.raises(ValidationError, match="unknown classifier 'svm'; known: broken, knn"):
            ReplayRequest(learner="svm")

    def test_the_setting_refuses_an_unknown_learner_naming_the_known(
        self, installed: Path, monkeypatch: pytest.MonkeyPatch
    ):
        from pydantic import ValidationError

        from app.settings import Settings

        monkeypatch.setenv("APP_SESSION__CLASSIFIER", "svm")
        with pytest.raises(ValidationError, match="unknown classifier 'svm'; known: broken, knn"):
            Settings()

    def test_a_label_outside_the_contract_is_a_clear_error(self, installed: Path):
        learner = make_classifier("waiter", n_features=2)
        learner.add([0.5, 0.5], "praise", 1.0)
        assert learner.suggest([0.5, 0.5]) == "praise"
        learner.add([0.1, 0.1], "wait", 1.0)  # a "not now": stored, never suggested
        with pytest.raises(LearnerContractError, match=r"'waiter' suggested 'wait'.*\(praise\)"):
            learner.suggest([0.1, 0.1])

    def test_a_raising_learner_fails_simulate_at_once(self, installed: Path, tmp_path: Path):
        import time

        from app.cli import main

        started = time.process_time()
        with pytest.raises(ZeroDivisionError, match="divides by nothing"):
            main(
                [
                    *("simulate", "--learner", "broken"),
                    *("--participants", "1", "--sessions", "1", "--out", str(tmp_path)),
                ]
            )
        # At its first tick, not after a session (one is about 2 s of CPU on an idle machine;
        # before, the run never ended: the clock moved on with no loop to tick).
        assert time.process_time() - started < 2.0


def test_the_settings_know_the_shipped_learners_by_the_registry_s_names():
    """Settings check a learner's name without importing the learners (the part map's floors):
    their list of shipped names is the registry's."""
    from app.learning.registry import CLASSIFIERS
    from app.settings import SHIPPED_LEARNERS

    assert set(SHIPPED_LEARNERS) == set(CLASSIFIERS)
