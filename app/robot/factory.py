"""The robot a setting names, one per session; adapters beyond the shipped ones are plug-ins.

A package adds a robot by an entry point in the `insitu.robots` group whose object is called
as `make(settings, hub, behaviour)` and returns a function from session id to that session's
robot; the shipped adapters are registered the same way in pyproject.toml.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib.metadata import entry_points

from app.realtime.hub import Hub
from app.robot.base import Robot
from app.robot.profile import PROFILES, RobotProfile, profile
from app.settings import RobotSettings

GROUP = "insitu.robots"
RobotFor = Callable[[int], Robot]
Maker = Callable[[RobotSettings, Hub, RobotProfile | None], RobotFor]


def virtual(settings: RobotSettings, hub: Hub, behaviour: RobotProfile | None) -> RobotFor:
    from app.robot.virtual import VirtualRobot

    return lambda session_id: VirtualRobot(hub, session_id, behaviour)


def mock(settings: RobotSettings, hub: Hub, behaviour: RobotProfile | None) -> RobotFor:
    from app.robot.mock import MockRobot

    return lambda session_id: MockRobot()


def espeak(settings: RobotSettings, hub: Hub, behaviour: RobotProfile | None) -> RobotFor:
    from app.robot.espeak import EspeakRobot

    speaker = EspeakRobot()
    return lambda session_id: speaker


def pepper(settings: RobotSettings, hub: Hub, behaviour: RobotProfile | None) -> RobotFor:
    from app.robot.pepper import PepperRobot, connect

    robot = PepperRobot(connect(settings.url), behaviour)
    return lambda session_id: robot


def ros(settings: RobotSettings, hub: Hub, behaviour: RobotProfile | None) -> RobotFor:
    from app.robot import ros as adapter

    robot = adapter.connect(settings.ros, behaviour or profile("ros"), timeout_s=settings.timeout_s)
    return lambda session_id: robot


def makers() -> dict[str, Maker]:
    """Every robot adapter installed, by name: the shipped ones and any a package registers."""
    found: dict[str, Maker] = {}
    for point in entry_points(group=GROUP):
        found[point.name] = point.load()
    return found


def robot_factory(settings: RobotSettings, hub: Hub) -> RobotFor:
    """A function from session id to that session's robot."""
    known = makers()
    make = known.get(settings.kind)
    if make is None:
        raise ValueError(
            f"no robot adapter {settings.kind!r}; installed: {', '.join(sorted(known))}"
        )
    behaviour = None
    if settings.profile is not None:
        behaviour = profile(settings.profile)
    elif (PROFILES / f"{settings.kind}.json").is_file():
        behaviour = profile(settings.kind)
    return make(settings, hub, behaviour)
