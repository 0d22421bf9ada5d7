"""A live session on a ROS robot chosen by setting: its readings reach the state, and a robot
that never answers costs robot_errors while the session's 2 Hz loop carries on."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

from app.auth.models import Role
from app.robot.profile import PROFILES
from tests.robot.fake_rosbridge import FakeRosbridge, until
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant


async def test_a_session_on_a_ros_robot_hears_its_heart_rate_and_outlives_its_silence(
    database_url: str, tmp_path: Path
):
    fake = await FakeRosbridge(speaking_topic="/speaking").start()
    # A new robot is a file: ros.json with a done signal for speech.
    behaviour = json.loads((PROFILES / "ros.json").read_text())
    behaviour["ros"]["speaking"] = {"topic": "/speaking", "type": "std_msgs/Bool"}
    (tmp_path / "talker.json").write_text(json.dumps({**behaviour, "name": "talker"}))
    robot = {
        "kind": "ros",
        "timeout_s": 0.2,
        "profile": str(tmp_path / "talker.json"),
        "ros": {"url": fake.url, "heart_rate_topic": "/heart_rate"},
    }
    try:
        # virtual_robot=True: no mock in its place, so the factory builds the setting's robot
        async with running_server(
            database_url, virtual_robot=True, robot=robot, session={"simulated_sensors": False}
        ) as server:
            token = await server.token(Role.INSTRUCTOR)
            pid = await make_participant(server, token)
            async with server.client(token=token) as tablet:
                sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
                await tablet.call("session.subscribe", session_id=sid)
                await until(lambda: "/heart_rate" in fake.subscribed, 5)
                await fake.send("/heart_rate", {"data": 131.0})
                await asyncio.sleep(0.05)
                await server.advance(1)
                states = await tablet.wait(
                    lambda: [s for s in tablet.of("state") if s["heart_rate_bpm"] == 131.0]
                )
                assert states[0]["sensors"]["heart_rate"]["accepted"] == 1

                await server.advance(10)  # the warm-up walk is validated and spoken
                await tablet.wait(lambda: fake.published("/speech"))
                assert not tablet.of("robot_error")  # it said it had finished, within 0.2 s
                fake.answers = False
                await tablet.call(
                    "action.initiate", session_id=sid, action_type="reward", style="positive"
                )
                error = await tablet.wait(lambda: tablet.of("robot_error"))
                assert error[0]["message"] == "ros: say timed out after 0.2 s"
                ticks = len(tablet.of("state"))
                await server.advance(2)
                await tablet.wait(lambda: len(tablet.of("state")) >= ticks + 4)
    finally:
        await fake.stop()
