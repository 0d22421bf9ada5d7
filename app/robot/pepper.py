"""Pepper or NAO through NAOqi's `qi` (optional: `pip install qi`, imported only when used).

Speech goes to ALAnimatedSpeech (falling back to ALTextToSpeech), eye colour to
ALLeds.fadeRGB on FaceLeds, lean to ALMotion on the hip pitch, animations to ALAnimationPlayer.
qi calls block, so each runs in a worker thread; speech is started asynchronously (`_async`).
"""

from __future__ import annotations

import asyncio
import importlib
from typing import Any

from app.robot.base import ALL_CAPABILITIES

EYE_RGB = {"green": 0x00FF00, "yellow": 0xFFD000, "blue": 0x0060FF, "white": 0xFFFFFF}
# Radians of hip pitch: a small lean reads as attention, a large one as a bow.
LEAN_RADIANS = {"forward": -0.15, "back": 0.1, "upright": 0.0}
ANIMATIONS = {
    "cheer": "animations/Stand/Gestures/Enthusiastic_4",
    "wave": "animations/Stand/Gestures/Hey_1",
}
FADE_S = 0.3


def connect(url: str) -> Any:
    """A connected qi session (`tcp://pepper.local:9559`)."""
    qi = importlib.import_module("qi")
    session = qi.Session()
    session.connect(url)
    return session


class PepperRobot:
    name = "pepper"
    capabilities = ALL_CAPABILITIES

    def __init__(self, session: Any) -> None:
        self._session = session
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
        path = ANIMATIONS.get(name, name)
        await asyncio.to_thread(self._animations.run, path, _async=True)

    async def lean(self, direction: str) -> None:
        if direction not in LEAN_RADIANS:
            raise ValueError(f"lean forward, back or upright, not {direction!r}")
        await asyncio.to_thread(
            self._motion.setAngles, ["HipPitch"], [LEAN_RADIANS[direction]], 0.1
        )

    async def eye_colour(self, colour: str) -> None:
        await asyncio.to_thread(self._leds.fadeRGB, "FaceLeds", EYE_RGB[colour], FADE_S)
