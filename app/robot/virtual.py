"""The virtual robot: a browser page (`/robot`) that speaks, leans and shows eye colour.

Commands go out on the hub channel `robot:<session id>`; the page subscribes over the
websocket and acts them out with the Web Speech API. It is the robot when no physical one is
connected; if no page is open, commands are logged and nothing waits. Animations go by the
names of its profile (seeds/robots/virtual.json), so a page that acts more of them is a file.
"""

from __future__ import annotations

from app.realtime.hub import Hub
from app.robot.profile import RobotProfile, profile
from app.robot.vocabulary import ALL_CAPABILITIES

ALL = "robot:all"


def channel(session_id: int) -> str:
    return f"robot:{session_id}"


def rest(hub: Hub, session_id: int, status: str) -> None:
    """Tell the robot pages the session has ended (`status`: completed or aborted), after its
    `session_ended` is committed: the page goes idle rather than keep the session's last line
    and eye colour for ever (issue 33, item 10)."""
    message = {"type": "robot", "command": "rest", "argument": status, "session_id": session_id}
    hub.publish(channel(session_id), message)
    hub.publish(ALL, message)


class VirtualRobot:
    name = "virtual"
    capabilities = ALL_CAPABILITIES

    def __init__(self, hub: Hub, session_id: int, behaviour: RobotProfile | None = None) -> None:
        self.profile = behaviour or profile("virtual")
        self._hub = hub
        self._channel = channel(session_id)
        self._session_id = session_id

    def _send(self, command: str, argument: str) -> None:
        message = {"type": "robot", "command": command, "argument": argument}
        self._hub.publish(self._channel, {**message, "session_id": self._session_id})
        self._hub.publish(ALL, {**message, "session_id": self._session_id})

    async def say(self, text: str) -> None:
        self._send("say", text)

    async def animate(self, name: str) -> None:
        self._send("animate", self.profile.animation(name))

    async def lean(self, direction: str) -> None:
        self.profile.lean(direction)  # refuses a direction the page cannot act
        self._send("lean", direction)

    async def eye_colour(self, colour: str) -> None:
        self.profile.rgb(colour)  # refuses a colour outside Table II's four
        self._send("eye_colour", colour)
