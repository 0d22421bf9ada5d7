"""The ROS adapter against a local rosbridge v2 server: commands, done signals, sensors, faults."""

from __future__ import annotations

import asyncio
import socket
import time
from collections.abc import AsyncIterator
from datetime import UTC, datetime

import pytest

from app.robot.base import command
from app.robot.profile import RobotProfile, RosProfile, Service, profile
from app.robot.ros import RosRobot
from app.robot.rosbridge import Rosbridge
from app.sensors.readings import SensorHub
from app.settings import RosSettings
from tests.robot.fake_rosbridge import FakeRosbridge, until

TIMEOUT_S = 0.5


@pytest.fixture
async def fake() -> AsyncIterator[FakeRosbridge]:
    server = await FakeRosbridge().start()
    yield server
    await server.stop()


def ros_profile(**ros: object) -> RobotProfile:
    base = profile("ros")
    return base.model_copy(update={"ros": RosProfile.model_validate(ros)})


async def robot_on(fake: FakeRosbridge, behaviour: RobotProfile | None = None, **sensors: object):
    bridge = Rosbridge(fake.url, connect_timeout_s=TIMEOUT_S)
    settings = RosSettings(url=fake.url, **sensors)  # type: ignore[arg-type]
    return RosRobot(bridge, behaviour or profile("ros"), sensors=settings)


class TestCommands:
    async def test_each_command_is_advertised_then_published_as_the_spec_writes_them(self, fake):
        robot = await robot_on(fake)
        for name, argument in [
            ("eye_colour", "blue"),
            ("say", "Next is a run for 5 minutes"),
            ("lean", "forward"),
            ("animate", "cheer"),
        ]:
            assert await command(robot, name, argument, timeout_s=TIMEOUT_S) is None
        await until(lambda: len(fake.received) == 8)
        await robot.close()
        ops = [(m["op"], m["topic"]) for m in fake.received]
        assert ops == [
            ("advertise", "/eye_colour"),
            ("publish", "/eye_colour"),
            ("advertise", "/speech"),
            ("publish", "/speech"),
            ("advertise", "/lean"),
            ("publish", "/lean"),
            ("advertise", "/animation"),
            ("publish", "/animation"),
        ]
        assert fake.advertised == {
            "/eye_colour": "std_msgs/ColorRGBA",
            "/speech": "std_msgs/String",
            "/lean": "std_msgs/Float32",
            "/animation": "std_msgs/String",
        }
        # ros.json: blue is #0060FF, so r 0, g 0x60/255, b 1
        assert fake.published("/eye_colour") == [{"r": 0.0, "g": 96 / 255, "b": 1.0, "a": 1.0}]
        assert fake.published("/speech") == [{"data": "Next is a run for 5 minutes"}]
        assert fake.published("/lean") == [{"data": -0.15}]
        assert fake.published("/animation") == [{"data": "cheer"}]
        assert all(isinstance(m.get("id"), str) for m in fake.received)

    async def test_a_topic_is_advertised_once_per_connection(self, fake):
        robot = await robot_on(fake)
        for _ in range(3):
            await command(robot, "say", "hello", timeout_s=TIMEOUT_S)
        await until(lambda: len(fake.of("publish")) == 3)
        await robot.close()
        assert len(fake.of("advertise")) == 1 and len(fake.of("publish")) == 3

    async def test_an_unknown_animation_is_refused_and_never_reaches_the_robot(self, fake):
        robot = await robot_on(fake)
        error = await command(robot, "animate", "backflip", timeout_s=TIMEOUT_S)
        assert error is not None and "has no animation 'backflip'" in error
        assert fake.received == []
        await robot.close()

    async def test_an_unknown_animation_plays_the_fallback_where_the_profile_has_one(self, fake):
        behaviour = profile("ros").model_copy(update={"fallback_animation": "nod"})
        robot = await robot_on(fake, behaviour)
        assert await command(robot, "animate", "backflip", timeout_s=TIMEOUT_S) is None
        await until(lambda: fake.published("/animation"))
        assert fake.published("/animation") == [{"data": "nod"}]
        await robot.close()

    async def test_pepper_over_naoqi_driver_gets_its_own_topics_and_a_joint_command(self, fake):
        robot = await robot_on(fake, profile("pepper"))
        for name, argument in [("lean", "forward"), ("animate", "cheer"), ("say", "Hello")]:
            assert await command(robot, name, argument, timeout_s=TIMEOUT_S) is None
        await until(lambda: len(fake.of("publish")) == 3)
        assert fake.advertised["/joint_angles"] == "naoqi_bridge_msgs/JointAnglesWithSpeed"
        # pepper.json: forward is -0.15 rad of HipPitch, at 0.1 of the joint's top speed
        assert fake.published("/joint_angles") == [
            {"joint_names": ["HipPitch"], "joint_angles": [-0.15], "speed": 0.1, "relative": 0}
        ]
        # naoqi_driver runs a path (it has a slash) with ALAnimationPlayer.run
        assert fake.published("/play_animation") == [
            {"data": "animations/Stand/Gestures/Enthusiastic_4"}
        ]
        assert fake.published("/speech") == [{"data": "Hello"}]
        await robot.close()

    def test_a_lean_topic_of_a_type_insitu_cannot_fill_is_refused(self):
        with pytest.raises(ValueError, match="a lean is published as one of"):
            RosProfile.model_validate({"lean": {"topic": "/lean", "type": "geometry_msgs/Twist"}})


class TestDoneSignals:
    async def test_speech_waits_until_the_speaking_topic_turns_false(self, fake):
        fake.speaking_topic = "/speaking"
        robot = await robot_on(
            fake, ros_profile(speaking={"topic": "/speaking", "type": "std_msgs/Bool"})
        )
        began = time.monotonic()
        assert await command(robot, "say", "Well done", timeout_s=TIMEOUT_S) is None
        assert time.monotonic() - began >= 0.04  # the fake speaks for 0.05 s
        assert fake.subscribed == {"/speaking": "subscribe:/speaking"}
        await robot.close()

    async def test_a_robot_that_never_says_it_has_finished_times_out_and_leaves_no_waiter(
        self, fake
    ):
        fake.answers = False
        robot = await robot_on(
            fake, ros_profile(speaking={"topic": "/speaking", "type": "std_msgs/Bool"})
        )
        began = time.monotonic()
        error = await command(robot, "say", "Well done", timeout_s=0.2)
        assert error == "ros: say timed out after 0.2 s"
        assert time.monotonic() - began < 0.5
        assert not any(robot.bridge._waits.values())  # cancelled, not left to pile up
        await robot.close()

    async def test_an_animation_service_reply_is_its_done_signal(self, fake):
        service = Service(service="/play_animation", type="insitu_msgs/PlayAnimation")
        robot = await robot_on(fake, ros_profile(animation_service=service.model_dump()))
        assert await command(robot, "animate", "cheer", timeout_s=TIMEOUT_S) is None
        (call,) = fake.of("call_service")
        assert call["service"] == "/play_animation" and call["args"] == ["cheer"]
        assert call["type"] == "insitu_msgs/PlayAnimation"  # rosbridge's C++ servers need it
        assert await robot.bridge.call_service("/play_animation", ["wave"]) == {"success": True}
        fake.failing_services.add("/play_animation")
        error = await command(robot, "animate", "cheer", timeout_s=TIMEOUT_S)
        assert error == (
            "ros: animate failed: /play_animation answered result=false: "
            "Service /play_animation failed: animation busy"
        )
        fake.answers = False
        error = await command(robot, "animate", "cheer", timeout_s=0.2)
        assert error == "ros: animate timed out after 0.2 s"
        assert robot.bridge._calls == {}
        await robot.close()


class TestFaults:
    async def test_a_robot_that_drops_fails_the_waiting_command_at_once_and_comes_back(self, fake):
        fake.answers = False  # it will never say it stopped speaking: only the drop ends the wait
        robot = await robot_on(
            fake, ros_profile(speaking={"topic": "/speaking", "type": "std_msgs/Bool"})
        )
        speaking = asyncio.create_task(command(robot, "say", "one", timeout_s=5.0))
        await until(lambda: fake.published("/speech"), 2)
        began = time.monotonic()
        await fake.drop()
        error = await speaking
        assert error is not None and "was lost" in error
        assert time.monotonic() - began < 1.0  # not the 5 s timeout
        fake.answers = True
        fake.speaking_topic = "/speaking"
        assert await command(robot, "say", "two", timeout_s=TIMEOUT_S) is None
        assert fake.connections == 2 and robot.bridge.connections == 2
        assert fake.advertised == {"/speech": "std_msgs/String"}  # advertised again
        assert "/speaking" in fake.subscribed  # subscribed again
        await robot.close()

    async def test_no_robot_at_the_address_is_an_error_within_the_timeout(self):
        with socket.socket() as free:  # a port nobody listens on
            free.bind(("127.0.0.1", 0))
            url = f"ws://127.0.0.1:{free.getsockname()[1]}"
        robot = RosRobot(Rosbridge(url, connect_timeout_s=0.2), profile("ros"))
        began = time.monotonic()
        error = await command(robot, "say", "hello", timeout_s=0.3)
        assert error is not None and error.startswith("ros: say ")
        assert time.monotonic() - began < 0.6
        await robot.close()


class Session:
    """What a live session gives a robot to feed: its submit, through the session's SensorHub."""

    def __init__(self) -> None:
        self.hub = SensorHub()
        self.now = 0.0

    def submit(self, reading):
        return self.hub.submit(reading, now=self.now, wall=datetime.now(UTC))


class TestSensors:
    async def test_sensor_topics_become_readings_checked_like_any_device(self, fake):
        robot = await robot_on(
            fake,
            heart_rate_topic="/heart_rate",
            speed_topic="/treadmill/speed",
            face_topic="/humans/faces/abc/facs",
        )
        session = Session()
        robot.sense(session.submit)
        await until(lambda: len(fake.subscribed) == 3)
        assert {m["topic"]: m["type"] for m in fake.of("subscribe")} == {
            "/heart_rate": "std_msgs/Float32",
            "/treadmill/speed": "std_msgs/Float32",
            "/humans/faces/abc/facs": "hri_msgs/FacialActionUnits",
        }
        intensity, confidence = [0.0] * 99, [0.9] * 99
        intensity[12], intensity[25], intensity[26] = 0.4, 0.2, 0.6
        await fake.send("/heart_rate", {"data": 142.0})
        await fake.send("/treadmill/speed", {"data": 2.5})  # m/s
        await fake.send(
            "/humans/faces/abc/facs", {"intensity": intensity, "confidence": confidence}
        )
        await fake.send("/heart_rate", {"data": 400.0})  # not a heart rate: the session refuses it
        await fake.send("/heart_rate", {"data": "fast"})  # not a number: the adapter refuses it
        await until(
            lambda: not (session.hub.rejected.get("heart_rate", 0) < 1 or not robot.rejected), 3
        )
        assert session.hub.fresh("heart_rate", 0.0) == {"bpm": 142.0}
        assert session.hub.fresh("speed", 0.0) == {"kmh": 9.0}  # 2.5 m/s x 3.6
        # ROS4HRI intensities are 0-1; the state's are OpenFace's 0-5; mouth is max(AU25, AU26)
        face = session.hub.fresh("face", 0.0)
        assert face == pytest.approx({"au12": 2.0, "mouth": 3.0})
        assert session.hub.rejected == {"heart_rate": 1}
        assert robot.rejected == {"heart_rate": 1}
        await robot.close()

    async def test_readings_come_again_after_the_robot_drops(self, fake, monkeypatch):
        monkeypatch.setattr("app.robot.ros.RECONNECT_S", 0.05)
        robot = await robot_on(fake, heart_rate_topic="/heart_rate")
        session = Session()
        robot.sense(session.submit)
        await until(lambda: "/heart_rate" in fake.subscribed)
        await fake.drop()
        await until(lambda: "/heart_rate" in fake.subscribed)
        await fake.send("/heart_rate", {"data": 120.0})
        await until(lambda: session.hub.fresh("heart_rate", 0.0))
        assert fake.connections == 2
        await robot.close()

    async def test_the_next_session_is_fed_after_the_last_one_went(self, fake, monkeypatch):
        monkeypatch.setattr("app.robot.ros.RECONNECT_S", 0.02)
        robot = await robot_on(fake, heart_rate_topic="/heart_rate")
        first = Session()
        robot.sense(first.submit)
        await until(lambda: "/heart_rate" in fake.subscribed)
        del first
        assert robot._sensing is not None
        await until(robot._sensing.done)  # nobody left to feed: the task ends
        second = Session()
        robot.sense(second.submit)
        await fake.send("/heart_rate", {"data": 99.0})
        await until(lambda: second.hub.fresh("heart_rate", 0.0))
        assert not robot._sensing.done()
        await robot.close()

    async def test_an_ended_session_is_not_fed(self, fake):
        robot = await robot_on(fake, heart_rate_topic="/heart_rate")
        session = Session()
        robot.sense(session.submit)
        del session  # the runner has gone: the robot holds it weakly
        assert robot._alive() == []
        await robot.close()
