"""Robot adapters: Pepper through a fake qi session, espeak-ng through a stand-in executable."""

from __future__ import annotations

import asyncio
import stat
from pathlib import Path

import pytest

from app.robot.base import command
from app.robot.espeak import EspeakRobot
from app.robot.mock import MockRobot
from app.robot.pepper import PepperRobot


class FakeService:
    def __init__(self, name: str, calls: list[tuple[str, str, tuple, dict]]) -> None:
        self.name, self.calls = name, calls

    def __getattr__(self, method: str):
        return lambda *args, **kwargs: self.calls.append((self.name, method, args, kwargs))


class FakeSession:
    def __init__(self, *, animated_speech: bool = True) -> None:
        self.calls: list[tuple[str, str, tuple, dict]] = []
        self.animated_speech = animated_speech

    def service(self, name: str) -> FakeService:
        if name == "ALAnimatedSpeech" and not self.animated_speech:
            raise RuntimeError("Cannot find service 'ALAnimatedSpeech'")
        return FakeService(name, self.calls)


class TestPepper:
    async def test_commands_reach_the_naoqi_services(self):
        session = FakeSession()
        pepper = PepperRobot(session)
        await pepper.eye_colour("blue")
        await pepper.say("Next is a run for 5 minutes")
        await pepper.lean("forward")
        await pepper.animate("cheer")
        assert session.calls == [
            ("ALLeds", "fadeRGB", ("FaceLeds", 0x0060FF, 0.3), {}),
            ("ALAnimatedSpeech", "say", ("Next is a run for 5 minutes",), {"_async": True}),
            ("ALMotion", "setAngles", (["HipPitch"], [-0.15], 0.1), {}),
            (
                "ALAnimationPlayer",
                "run",
                ("animations/Stand/Gestures/Enthusiastic_4",),
                {"_async": True},
            ),
        ]

    async def test_without_animated_speech_it_falls_back_to_text_to_speech(self):
        session = FakeSession(animated_speech=False)
        await PepperRobot(session).say("hello")
        assert session.calls[0][:2] == ("ALTextToSpeech", "say")

    async def test_a_bad_lean_is_an_error_not_a_crash(self):
        error = await command(PepperRobot(FakeSession()), "lean", "sideways")
        assert error is not None and "lean forward, back or upright" in error


class TestEspeak:
    async def test_speech_runs_the_executable(self, tmp_path: Path):
        record = tmp_path / "said.txt"
        fake = tmp_path / "espeak-ng"
        fake.write_text(f'#!/bin/sh\necho "$@" >> {record}\n')
        fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
        robot = EspeakRobot(executable=str(fake))
        assert robot.capabilities == {"say"}
        assert await command(robot, "say", "Well done") is None
        assert await command(robot, "eye_colour", "green") is None  # not supported: skipped
        process = robot._speaking
        assert process is not None
        await process.wait()
        assert record.read_text().strip() == "-s 160 -- Well done"

    def test_a_missing_executable_is_a_clear_error(self):
        with pytest.raises(RuntimeError, match="apt-get install espeak-ng"):
            EspeakRobot(executable="no-such-espeak")


class TestCommand:
    async def test_a_failing_robot_gives_an_error_message(self):
        robot = MockRobot()
        robot.broken = True
        assert await command(robot, "say", "hi") == "mock: say failed: robot is not responding"

    async def test_a_hanging_robot_times_out(self):
        robot = MockRobot()
        robot.hanging = True
        assert (
            await command(robot, "say", "hi", timeout_s=0.05) == "mock: say timed out after 0.05 s"
        )
        await asyncio.sleep(0)
