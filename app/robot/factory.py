"""The robot a setting names, one per session."""

from __future__ import annotations

from collections.abc import Callable

from app.realtime.hub import Hub
from app.robot.base import Robot
from app.robot.espeak import EspeakRobot
from app.robot.mock import MockRobot
from app.robot.pepper import PepperRobot, connect
from app.robot.virtual import VirtualRobot
from app.settings import RobotSettings


def robot_factory(settings: RobotSettings, hub: Hub) -> Callable[[int], Robot]:
    """A function from session id to that session's robot."""
    if settings.kind == "virtual":
        return lambda session_id: VirtualRobot(hub, session_id)
    if settings.kind == "mock":
        return lambda session_id: MockRobot()
    if settings.kind == "espeak":
        speaker = EspeakRobot()
        return lambda session_id: speaker
    pepper = PepperRobot(connect(settings.url))
    return lambda session_id: pepper
