"""Readings from devices: accepted into the state, or rejected by name with the session intact."""

from __future__ import annotations

from datetime import timedelta

import httpx
import pytest

from app.auth.models import Role
from app.sensors import service as sensors
from tests.sessions.live import CommandFailed, running_server
from tests.sessions.test_session_protocol import make_participant

RESTING = 65  # the test participant's resting heart rate


async def device_token(server, name: str = "polar-h10") -> str:
    async with server.app.state.sessionmaker() as db, db.begin():
        _, token = await sensors.add_device(db, name=name)
    return token


async def post(server, sid: int, token: str | None, body=None, *, content: str | None = None):
    headers = {} if token is None else {"X-Device-Token": token}
    async with httpx.AsyncClient(base_url=server.url) as http:
        if content is not None:
            headers["Content-Type"] = "application/json"
            return await http.post(
                f"/api/sessions/{sid}/readings", content=content, headers=headers
            )
        return await http.post(f"/api/sessions/{sid}/readings", json=body, headers=headers)


async def test_readings_reach_the_state_and_bad_ones_are_rejected_by_name(database_url: str):
    async with running_server(database_url, session={"simulated_sensors": False}) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        device = await device_token(server)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=sid)
            await server.advance(1)
            first = (await tablet.wait(lambda: tablet.of("state")))[0]
            assert first["heart_rate_bpm"] is None and "heart_rate" in first["missing"]
            assert first["sensors"]["heart_rate"]["stale"] is True

            ok = await post(
                server, sid, device, {"kind": "heart_rate", "bpm": 97.5, "rr_intervals": [0.61]}
            )
            assert ok.status_code == 202, ok.text
            assert ok.json() == {
                "accepted": "heart_rate",
                "values": {"bpm": 97.5},
                "device": "polar-h10",
            }
            mph = await post(server, sid, device, {"kind": "speed", "value": 5, "unit": "mph"})
            assert mph.json()["values"] == {"kmh": 8.047}  # 5 x 1.609344, stored in km/h

            wall = server.clock.wall()
            rejected = [
                (
                    {"kind": "heart_rate", "bpm": 300},
                    "out_of_range",
                    "heart rate 300 bpm is outside 25-250 bpm",
                ),
                ({"kind": "heart_rate", "bpm": 12}, "out_of_range", "heart rate 12 bpm"),
                (
                    {"kind": "heart_rate", "bpm": 90, "rr_intervals": [9.0]},
                    "out_of_range",
                    "RR interval 9 s",
                ),
                (
                    {"kind": "speed", "value": 45},
                    "out_of_range",
                    "speed 45 km/h is outside 0-30 km/h",
                ),
                (
                    {"kind": "speed", "value": 20, "unit": "mph"},
                    "out_of_range",
                    "speed 32.1869 km/h",
                ),
                ({"kind": "speed", "value": -1}, "out_of_range", "speed -1 km/h"),
                (
                    {
                        "kind": "face",
                        "au12": 1,
                        "au25": 0.5,
                        "au26": 0.2,
                        "confidence": 0.4,
                        "success": True,
                    },
                    "low_confidence",
                    "confidence 0.4",
                ),
                (
                    {
                        "kind": "face",
                        "au12": 1,
                        "au25": 0.5,
                        "au26": 0.2,
                        "confidence": 0.98,
                        "success": False,
                    },
                    "low_confidence",
                    "success=False",
                ),
                (
                    {
                        "kind": "heart_rate",
                        "bpm": 90,
                        "at": (wall + timedelta(minutes=5)).isoformat(),
                    },
                    "future",
                    "in the future",
                ),
                (
                    {
                        "kind": "heart_rate",
                        "bpm": 90,
                        "at": (wall - timedelta(minutes=5)).isoformat(),
                    },
                    "out_of_order",
                    "older than the last one",
                ),
            ]
            for body, code, words in rejected:
                answer = await post(server, sid, device, body)
                assert answer.status_code == 422, body
                detail = answer.json()["detail"]
                assert (detail["code"], detail["kind"]) == (code, body["kind"]), body
                assert words in detail["message"], (words, detail["message"])

            for content in [
                '{"kind": "heart_rate", "bpm": NaN}',
                '{"kind": "heart_rate", "bpm": Infinity}',
                '{"kind": "heart_rate", "bpm": "fast"}',
                '{"kind": "blood_pressure", "value": 1}',
                '{"kind": "heart_rate"',
            ]:
                answer = await post(server, sid, device, content=content)
                assert answer.status_code == 422, content
            assert (await post(server, sid, None, {"kind": "speed", "value": 8})).status_code == 401
            assert (
                await post(server, sid, "forged", {"kind": "speed", "value": 8})
            ).status_code == 401
            assert (
                await post(server, 999, device, {"kind": "speed", "value": 8})
            ).status_code == 404

            # The session is intact: the good readings are in the state, the bad ones counted.
            await server.advance(1)
            state = await tablet.wait(
                lambda: tablet.of("state")[-1]["heart_rate_bpm"] and tablet.of("state")[-1]
            )
            assert state["heart_rate_bpm"] == 97.5
            assert state["features"][8] == pytest.approx(97.5 / (2 * RESTING))
            assert state["speed_kmh"] == 8.047
            assert state["sensors"]["heart_rate"]["accepted"] == 1
            assert state["sensors"]["heart_rate"]["rejected"] == 5
            assert state["sensors"]["speed"]["rejected"] == 3
            assert state["sensors"]["face"]["rejected"] == 2

            # Silent for longer than 10 s: stale, and missing to the learner.
            await server.advance(11)
            stale = tablet.of("state")[-1]
            await tablet.wait(lambda: tablet.of("state")[-1]["sensors"]["heart_rate"]["stale"])
            stale = tablet.of("state")[-1]
            assert stale["heart_rate_bpm"] is None
            assert stale["features"][8] is None and "heart_rate" in stale["missing"]


async def test_devices_and_the_instructor_send_readings_over_the_websocket(database_url: str):
    async with running_server(database_url, session={"simulated_sensors": False}) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        device = await device_token(server, "treadmill-1")
        async with (
            server.client(token=token) as tablet,
            server.client(device_token=device) as strap,
        ):
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=sid)
            face = {
                "kind": "face",
                "au12": 2.5,
                "au25": 1.0,
                "au26": 3.0,
                "confidence": 0.95,
                "success": True,
            }
            assert (await strap.call("reading.submit", session_id=sid, reading=face))["values"] == {
                "au12": 2.5,
                "mouth": 3.0,
            }
            with pytest.raises(CommandFailed) as error:
                await strap.call(
                    "reading.submit", session_id=sid, reading={"kind": "heart_rate", "bpm": 251}
                )
            assert error.value.code == "out_of_range"
            # Manual entry: the instructor types the treadmill's speed from its display.
            await tablet.call(
                "reading.submit",
                session_id=sid,
                reading={"kind": "speed", "value": 6.0, "unit": "mph"},
            )
            await server.advance(1)
            state = await tablet.wait(
                lambda: tablet.of("state")[-1]["speed_mph"] and tablet.of("state")[-1]
            )
            assert state["speed_mph"] == 6.0
            assert state["features"][10] == 0.5 and state["features"][11] == 0.6  # AU / 5
            with pytest.raises(CommandFailed) as refused:
                await strap.call(
                    "action.initiate", session_id=sid, action_type="time", style="positive"
                )
            assert refused.value.code == "forbidden"
        async with server.client(kiosk=True) as kiosk:
            with pytest.raises(CommandFailed) as kiosk_refused:
                await kiosk.call(
                    "reading.submit", session_id=sid, reading={"kind": "speed", "value": 6.0}
                )
            assert kiosk_refused.value.code == "forbidden"


async def test_a_device_process_posts_to_the_server(database_url: str):
    from app.sensors.devices import Poster

    async with running_server(database_url, session={"simulated_sensors": False}) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        device = await device_token(server)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            async with httpx.AsyncClient() as http:
                poster = Poster(server.url, sid, device, client=http, now=server.clock.wall)
                assert await poster.send({"kind": "heart_rate", "bpm": 120})
                assert not await poster.send({"kind": "heart_rate", "bpm": 400})
            assert (poster.sent, poster.refused) == (1, 1)
            await tablet.call("session.subscribe", session_id=sid)
            await server.advance(1)
            state = await tablet.wait(lambda: tablet.of("state") and tablet.of("state")[-1])
            assert state["heart_rate_bpm"] == 120


async def test_relative_speed_uses_the_best_and_average_as_they_grow(database_url: str):
    async with running_server(database_url, session={"simulated_sensors": False}) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)  # a new participant: no average or best yet
        device = await device_token(server)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=sid)
            await server.advance(301)  # past the 5-minute warm-up: the first run
            body = {"kind": "speed", "value": 9.0, "at": server.clock.wall().isoformat()}
            assert (await post(server, sid, device, body)).status_code == 202
            await server.advance(1)
            state = await tablet.wait(
                lambda: tablet.of("state")[-1]["speed_kmh"] == 9.0 and tablet.of("state")[-1]
            )
            # Only 9 km/h so far: average and best are 9, so both ratios are 9 / 18.
            assert state["features"][6] == 0.5 and state["features"][7] == 0.5
            body = {"kind": "speed", "value": 12.0, "at": server.clock.wall().isoformat()}
            assert (await post(server, sid, device, body)).status_code == 202
            await server.advance(0.5)
            state = await tablet.wait(
                lambda: tablet.of("state")[-1]["speed_kmh"] == 12.0 and tablet.of("state")[-1]
            )
            assert state["features"][7] == 0.5  # a new best: 12 / (2 x 12)
            assert state["features"][6] > 0.5  # faster than the average so far
