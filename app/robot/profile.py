"""A robot's behaviour as data: its animations, eye colours and leans, one file per robot.

After WoZ4U's configuration files: `seeds/robots/<robot>.json` names what insitu asks for
(`cheer`, `green`, `forward`) in the robot's own terms (an animation path, an RGB colour, a hip
angle), and for a ROS robot the topics and services its driver listens on. A new robot is a
file, not code; every adapter that acts reads it.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StringConstraints

from app.settings import ROOT

PROFILES = ROOT / "seeds" / "robots"
MAX_PROFILE_BYTES = 256 * 1024  # a profile is a page of names; anything bigger is a mistake
# What the behaviour manager asks for (app/behaviour/manager.py): every profile must map them.
EYE_COLOURS = ("green", "yellow", "blue", "white")  # Table II: P, C, S, N
LEANS = ("forward", "back", "upright")
REQUIRED_ANIMATIONS = ("cheer",)

NAME_PATTERN = r"[a-z0-9_-]{1,32}"
Name = Annotated[str, StringConstraints(pattern=f"^{NAME_PATTERN}$")]
Hex = Annotated[str, StringConstraints(pattern=r"^#[0-9A-Fa-f]{6}$")]
# ROS graph names: a leading slash, then segments of letters, digits and underscores.
RosName = Annotated[str, StringConstraints(pattern=r"^(/[A-Za-z][A-Za-z0-9_]{0,63}){1,8}$")]
RosType = Annotated[
    str, StringConstraints(pattern=r"^[A-Za-z][A-Za-z0-9_]*/([A-Za-z0-9_]+/)?[A-Za-z0-9_]+$")
]


class UnknownBehaviour(ValueError):
    """The robot's profile has no such animation, colour or lean."""


class Topic(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    topic: RosName
    type: RosType


class Service(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    service: RosName
    type: RosType


def _naoqi_joint(angle: float, joint: str) -> dict[str, Any]:
    # naoqi_driver's /joint_angles: 0.1 of the joint's top speed, an absolute angle
    return {"joint_names": [joint], "joint_angles": [angle], "speed": 0.1, "relative": 0}


# A lean's message, by the lean topic's type: a bare angle, or naoqi_driver's joint command.
LEAN_MESSAGES: dict[str, Callable[[float, str], dict[str, Any]]] = {
    "std_msgs/Float32": lambda angle, joint: {"data": angle},
    "naoqi_bridge_msgs/JointAnglesWithSpeed": _naoqi_joint,
}


class RosProfile(BaseModel):
    """Where a ROS robot's driver listens. Defaults: naoqi_driver's `/speech` (std_msgs/String),
    the plain-string convention of its `/play_animation` for animations, std_msgs/ColorRGBA for
    the eyes (ROS has no standard LED topic) and a std_msgs/Float32 hip angle in radians
    (REP-103: SI units) for the lean."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    say: Topic = Topic(topic="/speech", type="std_msgs/String")
    animate: Topic = Topic(topic="/animation", type="std_msgs/String")
    lean: Topic = Topic(topic="/lean", type="std_msgs/Float32")
    lean_joint: Annotated[str, StringConstraints(pattern=r"^[A-Za-z0-9_]{1,32}$")] = "HipPitch"
    eye_colour: Topic = Topic(topic="/eye_colour", type="std_msgs/ColorRGBA")
    # The robot's done signal for speech, if it gives one: a std_msgs/Bool that is false once
    # it has stopped speaking (the "speaking"/"talking" topic most TTS nodes publish).
    speaking: Topic | None = None
    # Animations as a service call instead (the reply is the done signal), e.g. a player whose
    # request is one string, the animation's name.
    animation_service: Service | None = None

    def model_post_init(self, context: object) -> None:
        if self.lean.type not in LEAN_MESSAGES:
            known = ", ".join(LEAN_MESSAGES)
            raise ValueError(f"a lean is published as one of {known}, not {self.lean.type}")


class RobotProfile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    name: Name
    description: str = Field(default="", max_length=500)
    # insitu's name -> the robot's (a NAOqi animation path, a ROS animation name); at most 200.
    animations: dict[Name, Annotated[str, StringConstraints(min_length=1, max_length=200)]] = Field(
        max_length=200
    )
    # Played when asked for an animation the robot does not have; None: refuse it (robot_error).
    fallback_animation: Name | None = None
    eye_colours: dict[Literal["green", "yellow", "blue", "white"], Hex]
    lean_radians: dict[
        Literal["forward", "back", "upright"], Annotated[float, Field(ge=-0.5, le=0.5)]
    ]
    ros: RosProfile | None = None

    def model_post_init(self, context: object) -> None:
        missing = [c for c in EYE_COLOURS if c not in self.eye_colours]
        missing += [lean for lean in LEANS if lean not in self.lean_radians]
        missing += [a for a in REQUIRED_ANIMATIONS if a not in self.animations]
        if self.fallback_animation is not None and self.fallback_animation not in self.animations:
            missing.append(self.fallback_animation)
        if missing:
            raise ValueError(f"robot profile {self.name!r} does not map {', '.join(missing)}")

    def animation(self, name: str) -> str:
        """The robot's own name for an animation; the fallback if it has none; else refused."""
        found = self.animations.get(name)
        if found is None and self.fallback_animation is not None:
            found = self.animations[self.fallback_animation]
        if found is None:
            known = ", ".join(sorted(self.animations))
            raise UnknownBehaviour(f"{self.name} has no animation {name!r} (it has {known})")
        return found

    def rgb(self, colour: str) -> tuple[int, int, int]:
        """An eye colour as 0-255 red, green, blue."""
        value = self.eye_colours.get(colour)  # type: ignore[call-overload]
        if value is None:
            raise UnknownBehaviour(f"{self.name} has no eye colour {colour!r}")
        return int(value[1:3], 16), int(value[3:5], 16), int(value[5:7], 16)

    def lean(self, direction: str) -> float:
        """The hip angle, in radians, for leaning forward, back or upright."""
        value = self.lean_radians.get(direction)  # type: ignore[call-overload]
        if value is None:
            raise UnknownBehaviour(f"lean forward, back or upright, not {direction!r}")
        return float(value)


def load(path: Path) -> RobotProfile:
    """A profile read and checked from a JSON file (ValueError, naming the file, if it is bad)."""
    if path.stat().st_size > MAX_PROFILE_BYTES:
        raise ValueError(f"{path} is over {MAX_PROFILE_BYTES} bytes")
    try:
        return RobotProfile.model_validate(json.loads(path.read_text(encoding="utf-8")))
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from error


@lru_cache(maxsize=32)
def profile(name_or_path: str) -> RobotProfile:
    """A shipped profile by name (`pepper`: seeds/robots/pepper.json), or a file by its path."""
    path = Path(name_or_path)
    if path.suffix != ".json":
        if re.fullmatch(NAME_PATTERN, name_or_path) is None:  # no path tricks in a name
            raise ValueError(f"no robot profile {name_or_path!r}")
        path = PROFILES / f"{name_or_path}.json"
    if not path.is_file():
        shipped = ", ".join(sorted(p.stem for p in PROFILES.glob("*.json")))
        raise ValueError(f"no robot profile {name_or_path!r} (shipped: {shipped})")
    return load(path)
