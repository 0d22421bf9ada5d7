"""Robot behaviour as data: every shipped profile loads, and what a profile lacks is handled."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pydantic import ValidationError

from app.realtime.hub import Hub
from app.robot.base import command
from app.robot.factory import robot_factory
from app.robot.pepper import PepperRobot
from app.robot.profile import PROFILES, RobotProfile, UnknownBehaviour, load, profile
from app.robot.virtual import VirtualRobot
from app.settings import RobotSettings
from tests.robot.test_robots import FakeSession

SHIPPED = sorted(PROFILES.glob("*.json"))


def test_the_shipped_profiles_are_pepper_nao_virtual_and_ros():
    assert [p.stem for p in SHIPPED] == ["nao", "pepper", "ros", "virtual"]


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_every_shipped_profile_loads_and_maps_what_the_behaviour_manager_asks_for(path: Path):
    loaded = load(path)
    assert loaded.name == path.stem
    assert loaded.animation("cheer")
    for colour in ("green", "yellow", "blue", "white"):
        assert all(0 <= c <= 255 for c in loaded.rgb(colour))
    for direction in ("forward", "back", "upright"):
        assert -0.5 <= loaded.lean(direction) <= 0.5


def test_a_profile_without_cheer_or_a_colour_is_refused(tmp_path: Path):
    data = json.loads((PROFILES / "ros.json").read_text())
    del data["animations"]["cheer"]
    del data["eye_colours"]["white"]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="does not map white, cheer"):
        load(bad)


def test_a_profile_with_an_unknown_field_or_a_bad_topic_is_refused():
    data = json.loads((PROFILES / "pepper.json").read_text())
    with pytest.raises(ValidationError):
        RobotProfile.model_validate({**data, "tablet": True})
    data["ros"]["say"]["topic"] = "speech; rm -rf"
    with pytest.raises(ValidationError):
        RobotProfile.model_validate(data)


def test_a_profile_name_cannot_walk_out_of_the_profiles_folder():
    with pytest.raises(ValueError, match="no robot profile"):
        profile("../../etc/passwd")
    with pytest.raises(ValueError, match="shipped: nao, pepper, ros, virtual"):
        profile("hal9000")


def test_an_unknown_animation_is_refused_by_name():
    with pytest.raises(UnknownBehaviour, match="pepper has no animation 'backflip'"):
        profile("pepper").animation("backflip")


class TestAdaptersReadTheirProfile:
    async def test_pepper_plays_the_paths_of_its_file(self):
        session = FakeSession()
        robot = PepperRobot(session)
        assert await command(robot, "animate", "nod") is None
        assert session.calls[-1][2] == ("animations/Stand/Gestures/Yes_1",)
        error = await command(robot, "animate", "backflip")
        assert (
            error == "pepper: animate failed: pepper has no animation 'backflip' (it has "
            "cheer, nod, think, wave)"
        )

    async def test_nao_is_pepper_with_another_file(self):
        session = FakeSession()
        robot = PepperRobot(session, profile("nao"))
        await robot.animate("cheer")
        assert session.calls[-1][2] == ("animations/Stand/Gestures/Enthusiastic_5",)

    async def test_the_virtual_page_falls_back_to_cheer(self):
        hub = Hub()
        got: list[dict[str, object]] = []

        class Page:
            def push(self, channel: str, message: dict[str, object]) -> None:
                got.append(message)

        hub.subscribe("robot:7", Page())
        robot = VirtualRobot(hub, 7)
        assert await command(robot, "animate", "backflip") is None
        assert got[-1]["argument"] == "cheer"

    def test_the_factory_gives_each_kind_its_file_and_a_setting_another(self):
        hub = Hub()
        robot = robot_factory(RobotSettings(kind="virtual"), hub)(1)
        assert isinstance(robot, VirtualRobot) and robot.profile.name == "virtual"
        robot = robot_factory(RobotSettings(kind="virtual", profile="ros"), hub)(1)
        assert isinstance(robot, VirtualRobot) and robot.profile.name == "ros"
