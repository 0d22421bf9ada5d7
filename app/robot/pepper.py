"""Pepper or NAO through NAOqi's `qi` (optional: `pip install qi`, imported only when used).

Speech goes to ALAnimatedSpeech (falling back to ALTextToSpeech), eye colour to
ALLeds.fadeRGB on FaceLeds, lean to ALMotion on the hip pitch, animations to ALAnimationPlayer;
the animation paths, colours and angles come from the robot's profile (seeds/robots/pepper.json).
qi calls block, so each runs in a worker thread; speech is started asynchronously (`_async`).
"""

from __future__ import annotations

import asyncio
import importlib
from typing import Any

from app.robot.profile import RobotProfile, profile
from app.robot.vocabulary import ALL_CAPABILITIES

FADE_S = 0.3
# 0.1 of the maximum joint speed: a small, slow lean reads as attention, a fast one as a lurch.
LEAN_SPEED = 0.1


def connect(url: str) -> Any:
    """A connected qi session (`tcp://pepper.local:9559`)."""
    qi = importlib.import_module("qi")
    session = qi.Session()
    session.connect(url)
    return session


class PepperRobot:
    name = "pepper"
    capabilities = ALL_CAPABILITIES

    def __init__(self, session: Any, behaviour: RobotProfile | None = None) -> None:
        self._session = session
        self.profile = behaviour or profile("pepper")
        try:
            self._speech = session.service("ALAnimatedSpeech")
        except RuntimeError:
            self._speech = session.service("ALTextToSpeech")
        self._leds = session.service("ALLeds")
        self._motion = session.service("ALMotion")
        self._animations = session.service("ALAnimationPlayer")

    async def say(self, text: str) -> None:
        await asyncio.to_thread(self._speech.say, text, _async=True)

    async def animate(self, name: str) -> None:
        path = self.profile.animation(name)
        await asyncio.to_thread(self._animations.run, path, _async=True)

    async def lean(self, direction: str) -> None:
        angle = self.profile.lean(direction)
        await asyncio.to_thread(self._motion.setAngles, ["HipPitch"], [angle], LEAN_SPEED)

    async def eye_colour(self, colour: str) -> None:
        red, green, blue = self.profile.rgb(colour)
        rgb = red << 16 | green << 8 | blue  # ALLeds takes 0x00RRGGBB
        await asyncio.to_thread(self._leds.fadeRGB, "FaceLeds", rgb, FADE_S)
