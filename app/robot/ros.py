"""A ROS robot over rosbridge: no ROS install on the server, only a websocket to the robot.

Speech, animations, leans and eye colours are published on the topics of the robot's profile
(seeds/robots/<robot>.json, `ros`; defaults in app/robot/profile.py RosProfile). Where the robot
gives a done signal (a `speaking` topic that turns false, or an animation service's reply) a
command waits for it; `app/robot/base.py command()` bounds every wait by the robot timeout, so a
robot that never answers costs a `robot_error`, never the session's loop.

Sensors: heart rate, treadmill speed and facial action units on the topics RosSettings names
are turned into readings and go through the same checks as any device's (app/sensors/readings.py)
into every live session that uses this robot.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import weakref
from collections.abc import Callable

import websockets
from pydantic import ValidationError

from app.kit.tasks import never_silent
from app.robot.profile import LEAN_MESSAGES, RobotProfile, RosProfile
from app.robot.rosbridge import Message, Rosbridge
from app.robot.vocabulary import ALL_CAPABILITIES
from app.sensors.readings import FaceIn, HeartRateIn, ReadingRejected, SpeedIn
from app.settings import RosSettings

log = logging.getLogger("insitu.robot.ros")
KMH_PER_MS = 3.6  # REP-103: ROS speeds are in m/s; readings are in km/h
OPENFACE_MAX = 5.0  # the state's action units are OpenFace intensities, 0-5
# FACS codes, which index hri_msgs/FacialActionUnits' arrays (0 is the neutral face).
AU12, AU25, AU26 = 12, 25, 26
RECONNECT_S = 2.0  # how often sensing tries a lost rosbridge again

Reading = HeartRateIn | SpeedIn | FaceIn
Submit = Callable[[Reading], object]


class RosRobot:
    name = "ros"
    capabilities = ALL_CAPABILITIES

    def __init__(
        self,
        bridge: Rosbridge,
        behaviour: RobotProfile,
        *,
        sensors: RosSettings | None = None,
    ) -> None:
        self.bridge = bridge
        self.profile = behaviour
        self.topics = behaviour.ros or RosProfile()
        self.sensors = sensors or RosSettings()
        self._sinks: list[weakref.WeakMethod[Submit] | Callable[[], Submit]] = []
        self._sensing: asyncio.Task[None] | None = None
        self.rejected: dict[str, int] = {}  # readings refused before a session saw them

    async def say(self, text: str) -> None:
        speaking = self.topics.speaking
        if speaking is None:
            await self._publish(self.topics.say.topic, self.topics.say.type, {"data": text})
            return
        await self.bridge.subscribe(speaking.topic, speaking.type, _ignore)
        with self.bridge.expecting(speaking.topic, lambda msg: msg.get("data") is False) as done:
            await self._publish(self.topics.say.topic, self.topics.say.type, {"data": text})
            await done

    async def animate(self, name: str) -> None:
        animation = self.profile.animation(name)  # refuses one the robot does not have
        service = self.topics.animation_service
        if service is not None:
            await self.bridge.call_service(service.service, [animation], type_=service.type)
            return
        await self._publish(
            self.topics.animate.topic, self.topics.animate.type, {"data": animation}
        )

    async def lean(self, direction: str) -> None:
        angle = self.profile.lean(direction)
        message = LEAN_MESSAGES[self.topics.lean.type](angle, self.topics.lean_joint)
        await self._publish(self.topics.lean.topic, self.topics.lean.type, message)

    async def eye_colour(self, colour: str) -> None:
        red, green, blue = self.profile.rgb(colour)
        rgba = {"r": red / 255, "g": green / 255, "b": blue / 255, "a": 1.0}
        await self._publish(self.topics.eye_colour.topic, self.topics.eye_colour.type, rgba)

    async def _publish(self, topic: str, type_: str, msg: Message) -> None:
        await self.bridge.publish(topic, type_, msg)

    # -- sensors -------------------------------------------------------------------------------

    def sense(self, submit: Submit) -> None:
        """Feed this session the robot's sensor readings (held weakly: an ended session goes)."""
        try:
            self._sinks.append(weakref.WeakMethod(submit))
        except TypeError:  # a plain function, not a bound method
            self._sinks.append(lambda: submit)
        # Started again if it ended when the last session it fed went.
        if (self._sensing is None or self._sensing.done()) and self._topics():
            self._sensing = asyncio.create_task(self._keep_sensing(), name="ros-sensing")
            self._sensing.add_done_callback(never_silent)

    def _topics(self) -> dict[str, tuple[str, str]]:
        s = self.sensors
        found = {
            "heart_rate": (s.heart_rate_topic, "std_msgs/Float32"),
            "speed": (s.speed_topic, "std_msgs/Float32"),
            "face": (s.face_topic, "hri_msgs/FacialActionUnits"),
        }
        return {kind: (topic, type_) for kind, (topic, type_) in found.items() if topic}

    async def _keep_sensing(self) -> None:
        """Subscribe, then connect again whenever the robot drops (rosbridge forgets us then)."""
        subscribed = False
        while self._alive():
            try:
                if not subscribed:
                    for kind, (topic, type_) in self._topics().items():
                        await self.bridge.subscribe(topic, type_, self._on(kind))
                    subscribed = True
                elif not self.bridge.connected:
                    await self.bridge.connect()  # subscribes again to every topic
            except (OSError, TimeoutError, websockets.WebSocketException) as error:
                log.info("rosbridge at %s is not reachable: %s", self.bridge.url, error)
            await asyncio.sleep(RECONNECT_S)

    def _alive(self) -> list[Submit]:
        alive = [submit for sink in self._sinks if (submit := sink()) is not None]
        self._sinks = [sink for sink in self._sinks if sink() is not None]
        return alive

    def _on(self, kind: str) -> Callable[[Message], None]:
        def handle(msg: Message) -> None:
            try:
                reading = _reading(kind, msg, self.sensors.face_intensity_max)
            except (ValidationError, TypeError, ValueError, IndexError):
                self.rejected[kind] = self.rejected.get(kind, 0) + 1
                return
            for submit in self._alive():
                # A refused one is counted by the session (its sensors' `rejected`).
                with contextlib.suppress(ReadingRejected):
                    submit(reading)

        return handle

    async def close(self) -> None:
        if self._sensing is not None:
            self._sensing.cancel()
        await self.bridge.close()


def _reading(kind: str, msg: Message, face_max: float) -> Reading:
    """A ROS message as the reading a device would post (checked by the session, not here)."""
    if kind == "heart_rate":
        return HeartRateIn(kind="heart_rate", bpm=msg["data"])
    if kind == "speed":
        return SpeedIn(kind="speed", value=float(msg["data"]) * KMH_PER_MS, unit="kmh")
    intensity, confidence = msg["intensity"], msg["confidence"]
    if not isinstance(intensity, list) or not isinstance(confidence, list):
        raise TypeError("intensity and confidence must be arrays")
    scale = OPENFACE_MAX / face_max
    return FaceIn(
        kind="face",
        au12=float(intensity[AU12]) * scale,
        au25=float(intensity[AU25]) * scale,
        au26=float(intensity[AU26]) * scale,
        confidence=min(float(confidence[i]) for i in (AU12, AU25, AU26)),
        success=True,
    )


def _ignore(msg: Message) -> None:
    """The speaking topic is read by `expecting`; nothing else need see it."""


def connect(settings: RosSettings, behaviour: RobotProfile, *, timeout_s: float) -> RosRobot:
    """The robot; it connects to rosbridge on its first command or reading."""
    return RosRobot(
        Rosbridge(settings.url, connect_timeout_s=timeout_s), behaviour, sensors=settings
    )
