"""Issue 17, items 8 and 13: devices act only within their part.

Readings come from sensors only, each for the one live session it serves. A kiosk starts the
scheduled condition and the next run, and answers, moves and rates only in its own session.
"""

from __future__ import annotations

import httpx
import pytest

from app.auth.models import Role
from app.sensors import service as sensors
from tests.sessions.live import CommandFailed, running_server
from tests.sessions.test_session_protocol import make_participant

HEART_RATE = {"kind": "heart_rate", "bpm": 97.5, "rr_intervals": [0.61]}


async def _device(server, name: str, role: str) -> str:
    async with server.app.state.sessionmaker() as db, db.begin():
        _, token = await sensors.add_device(db, name=name, role=role)
    return token


async def _post(server, sid: int, token: str, body=HEART_RATE) -> httpx.Response:
    async with httpx.AsyncClient(base_url=server.url) as http:
        return await http.post(
            f"/api/sessions/{sid}/readings", json=body, headers={"X-Device-Token": token}
        )


async def _code(client, type_: str, **body) -> str:
    with pytest.raises(CommandFailed) as error:
        await client.call(type_, **body)
    return error.value.code


class TestReadingsComeFromTheSessionsSensors:
    async def test_kiosk_and_robot_tokens_post_no_readings(self, database_url: str):
        async with running_server(database_url, session={"simulated_sensors": False}) as server:
            token = await server.token(Role.INSTRUCTOR)
            pid = await make_participant(server, token)
            kiosk = await _device(server, "kiosk 1", "kiosk")
            robot = await _device(server, "pepper", "robot")
            async with server.client(token=token) as tablet:
                sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
                for device in (kiosk, robot):
                    refused = await _post(server, sid, device, {"kind": "heart_rate", "bpm": 240})
                    assert refused.status_code == 403
                    assert "only sensors" in refused.json()["detail"]
                await tablet.call("session.subscribe", session_id=sid)
                await server.advance(1)
                assert all(s["heart_rate_bpm"] is None for s in tablet.of("state"))

    async def test_a_sensor_serves_one_live_session_at_a_time(self, database_url: str):
        async with running_server(database_url, session={"simulated_sensors": False}) as server:
            token = await server.token(Role.INSTRUCTOR)
            first_pid = await make_participant(server, token)
            second_pid = await make_participant(server, token, display_name="Bo", code="T02")
            strap = await _device(server, "polar-h10", "sensor")
            async with (
                server.client(token=token) as tablet,
                server.client(device_token=strap) as strap_socket,
            ):
                first = (await tablet.call("session.start", participant_id=first_pid))["session_id"]
                second = (await tablet.call("session.start", participant_id=second_pid))[
                    "session_id"
                ]
                assert (await _post(server, first, strap)).status_code == 202  # binds it
                assert (await _post(server, first, strap)).status_code == 202
                other = await _post(server, second, strap)
                assert other.status_code == 403
                assert other.json()["detail"] == f"this sensor serves session {first} while it runs"
                assert (
                    await _code(
                        strap_socket, "reading.submit", session_id=second, reading=HEART_RATE
                    )
                    == "forbidden"
                )
                await tablet.call("reading.submit", session_id=second, reading=HEART_RATE)  # staff
                await tablet.call("session.stop", session_id=first)
                assert (await _post(server, second, strap)).status_code == 202  # free again
                assert (await _post(server, first, strap)).status_code == 404


class TestAKioskKeepsToTheStudy:
    @pytest.mark.parametrize(
        "override", [{"condition": "autonomous"}, {"week": 9, "run": 3}, {"condition": None}]
    )
    async def test_a_kiosk_may_not_choose_the_condition_or_the_run(
        self, database_url: str, override: dict
    ):
        async with running_server(database_url) as server:
            token = await server.token(Role.INSTRUCTOR)
            pid = await make_participant(server, token)
            async with server.client(kiosk=True) as kiosk:
                with pytest.raises(CommandFailed) as refused:
                    await kiosk.call("session.start", participant_id=pid, **override)
                assert refused.value.code == "forbidden"
                assert "are for staff" in str(refused.value)
                started = await kiosk.call("session.start", participant_id=pid)
            assert (started["condition"], started["week"], started["run"]) == (
                "supervised",
                1,
                1,
            )

    async def test_staff_still_choose_the_condition_and_the_run(self, database_url: str):
        async with running_server(database_url) as server:
            token = await server.token(Role.INSTRUCTOR)
            pid = await make_participant(server, token)
            async with server.client(token=token) as tablet:
                started = await tablet.call(
                    "session.start", participant_id=pid, condition="heuristic", week=2, run=1
                )
            assert (started["condition"], started["week"]) == ("heuristic", 2)

    async def test_a_kiosk_answers_only_its_own_sessions_pre_question(self, database_url: str):
        async with running_server(database_url) as server:
            token = await server.token(Role.INSTRUCTOR)
            pid = await make_participant(server, token)
            async with (
                server.client(token=token) as tablet,
                server.client(kiosk=True) as own,
                server.client(kiosk=True) as other,
            ):
                sid = (await own.call("session.start", participant_id=pid))["session_id"]
                await own.call("session.subscribe", session_id=sid)
                await other.call("session.subscribe", session_id=sid)  # watching is allowed
                await tablet.call("session.subscribe", session_id=sid)
                await server.advance(1)
                await tablet.call(
                    "action.initiate", session_id=sid, action_type="check_user", style="sympathetic"
                )
                await own.wait(lambda: own.of("pre_prompt"))
                assert (
                    await _code(other, "pre.answer", session_id=sid, answer="not_great")
                    == "forbidden"
                )
                await own.call("pre.answer", session_id=sid, answer="good")
                answered = await tablet.wait(lambda: tablet.of("pre_answered"))
                assert [a["answer"] for a in answered] == ["good"]

    async def test_a_session_started_on_the_tablet_belongs_to_the_first_kiosk_to_watch_it(
        self, database_url: str
    ):
        async with running_server(database_url) as server:
            token = await server.token(Role.INSTRUCTOR)
            pid = await make_participant(server, token)
            paired = await _device(server, "kiosk by treadmill 1", "kiosk")
            async with server.client(token=token) as tablet:
                sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
                async with server.client(device_token=paired) as kiosk:
                    await kiosk.call("session.subscribe", session_id=sid)
                async with server.client(kiosk=True) as stranger:
                    await stranger.call("session.subscribe", session_id=sid)
                    await server.advance(1)
                    await tablet.call(
                        "action.initiate",
                        session_id=sid,
                        action_type="check_user",
                        style="sympathetic",
                    )
                    await stranger.wait(lambda: stranger.of("pre_prompt"))
                    assert (
                        await _code(stranger, "pre.answer", session_id=sid, answer="ok")
                        == "forbidden"
                    )
                # the paired kiosk reconnects and keeps its session
                async with server.client(device_token=paired) as kiosk:
                    await kiosk.call("pre.answer", session_id=sid, answer="ok")

    async def test_a_kiosk_plays_only_its_own_tutor_and_companion_sessions(self, database_url: str):
        async with running_server(database_url) as server:
            token = await server.token(Role.INSTRUCTOR)
            first = await make_participant(server, token)
            second = await make_participant(server, token, display_name="Bo", code="T02")
            async with server.client(kiosk=True) as own, server.client(kiosk=True) as other:
                tutor = (await own.call("nonogram.start", participant_id=first))["session_id"]
                move = {"session_id": tutor, "row": 0, "column": 0, "mark": "fill"}
                assert await _code(other, "nonogram.move", **move) == "forbidden"
                assert await _code(other, "nonogram.undo", session_id=tutor) == "forbidden"
                await own.call("nonogram.move", **move)
                companion = (await own.call("companion.start", participant_id=second))["session_id"]
                for type_, body in (
                    ("companion.pick", {"activity": "x"}),
                    ("companion.stop_activity", {}),
                    ("companion.confirm", {"stop": True}),
                    ("companion.rate", {"rating": 5}),
                ):
                    assert await _code(other, type_, session_id=companion, **body) == "forbidden"
