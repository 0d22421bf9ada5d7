"""Each role's allowed and refused actions over websockets, and pairing kiosks and robots."""

from __future__ import annotations

import httpx
import pytest

from app.auth.models import Role
from tests.sessions.live import CommandFailed, running_server
from tests.sessions.test_session_protocol import make_participant


async def pair(server, token: str, role: str, name: str) -> str:
    async with httpx.AsyncClient(base_url=server.url) as http:
        code = await http.post(
            "/api/devices/pairing",
            json={"name": name, "role": role},
            headers={"Authorization": f"Bearer {token}"},
        )
        assert code.status_code == 201
        paired = await http.post("/api/devices/pair", json={"code": code.json()["code"]})
        assert paired.status_code == 200 and paired.json()["role"] == role
        again = await http.post("/api/devices/pair", json={"code": code.json()["code"]})
        assert again.status_code == 404  # single use
        return str(paired.json()["token"])


async def refused(client, type_: str, **body) -> str:
    with pytest.raises(CommandFailed) as error:
        await client.call(type_, **body)
    return error.value.code


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_what_each_role_may_do(database_url: str) -> None:
    async with running_server(
        database_url, auth={"secret_key": "k" * 48, "open_kiosk": False}
    ) as server:
        instructor = await server.token(Role.INSTRUCTOR)
        researcher = await server.token(Role.RESEARCHER)
        pid = await make_participant(server, instructor)
        kiosk_token = await pair(server, instructor, "kiosk", "kiosk by treadmill 1")
        robot_token = await pair(server, instructor, "robot", "pepper")

        # Unpaired kiosks and robots are refused when the kiosk is not open.
        with pytest.raises(CommandFailed) as unpaired:
            async with server.client(kiosk=True):
                pass
        assert unpaired.value.code == "unpaired"

        async with (
            server.client(device_token=kiosk_token) as kiosk,
            server.client(device_token=robot_token) as robot,
            server.client(token=researcher) as watcher,
            server.client(token=instructor) as tablet,
        ):
            people = await kiosk.call("participants.list")
            assert set(people[0]) == {
                "id",
                "display_name",
                "icon",
                "busy",
                "week",
                "run",
            }  # nothing else
            sid = (await kiosk.call("session.start", participant_id=pid))["session_id"]
            assert (
                await refused(
                    kiosk, "action.initiate", session_id=sid, action_type="time", style="positive"
                )
                == "forbidden"
            )
            assert await refused(kiosk, "session.stop", session_id=sid) == "forbidden"
            assert (
                await refused(
                    kiosk,
                    "reading.submit",
                    session_id=sid,
                    reading={"kind": "heart_rate", "bpm": 90},
                )
                == "forbidden"
            )
            assert await refused(robot, "session.start", participant_id=pid) == "forbidden"
            await robot.call("robot.subscribe", session_id=sid)
            assert (
                await refused(
                    watcher, "action.initiate", session_id=sid, action_type="time", style="positive"
                )
                == "forbidden"
            )
            assert await refused(watcher, "session.start", participant_id=pid) == "forbidden"
            # researchers watch
            await watcher.call("session.subscribe", session_id=sid, after_seq=0)
            initiate = {"session_id": sid, "action_type": "time", "style": "positive"}
            assert await refused(tablet, "action.initiate", **initiate) == "starting"
            await server.advance(1)
            await tablet.call("action.initiate", **initiate)
            assert await refused(kiosk, "nonogram.stop", session_id=sid) == "forbidden"
            await tablet.call("session.stop", session_id=sid)

        async with httpx.AsyncClient(base_url=server.url) as http:
            assert (
                await http.post("/api/devices/pair", json={"code": "000000"})
            ).status_code == 404
            for _ in range(5):
                await http.post("/api/devices/pair", json={"code": "123456"})
            assert (
                await http.post("/api/devices/pair", json={"code": "654321"})
            ).status_code == 429
            kiosk_pairing = await http.post(
                "/api/devices/pairing",
                json={"name": "x"},
                headers={"Authorization": f"Bearer {researcher}"},
            )
            assert kiosk_pairing.status_code == 403  # instructors and admins pair devices


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_open_kiosks_outside_production(database_url: str) -> None:
    async with running_server(database_url) as server, server.client(kiosk=True) as kiosk:
        assert await kiosk.call("ping") == {"pong": True}  # the test environment: open
