"""The activity companion over websockets on the simulated clock: kiosk, robot, log, evaluation."""

from __future__ import annotations

import httpx
import pytest
from sqlalchemy import select

from app.auth.models import Role
from app.scenarios.companion.catalogue import ACTIVITIES
from app.sessions.models import Session, SessionEvent
from tests.sessions.live import CommandFailed, running_server
from tests.sessions.test_session_protocol import make_participant

SHORT = {"session_s": 300.0, "time_scale": 0.1}  # 5 minutes; a 3-minute song lasts 18 s


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_a_session_of_activities_from_the_kiosk(database_url: str) -> None:
    async with running_server(database_url, companion=SHORT) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        headers = {"Authorization": f"Bearer {token}"}
        survey = {a.name: 5 if a.category == "videos" else 1 for a in ACTIVITIES}
        async with httpx.AsyncClient(base_url=server.url, headers=headers) as http:
            assert (
                await http.put(f"/api/participants/{pid}/survey", json={"ratings": survey})
            ).status_code == 204
            bad = await http.put(f"/api/participants/{pid}/survey", json={"ratings": {"opera": 3}})
            assert bad.status_code == 422
            assert (await http.get(f"/api/participants/{pid}/survey")).json()["ratings"] == survey

        async with server.client(kiosk=True) as kiosk, server.client(token=token) as tablet:
            view = await kiosk.call("companion.start", participant_id=pid, condition="explicit")
            sid = view["session_id"]
            await kiosk.call("session.subscribe", session_id=sid, after_seq=0)
            await tablet.call("session.subscribe", session_id=sid, after_seq=0)
            with pytest.raises(CommandFailed) as busy:
                await kiosk.call("nonogram.start", participant_id=pid)
            assert busy.value.code == "already_running"

            ratings = 0
            stopped = False
            for _ in range(2000):
                if server.app.state.companions.live.get(sid) is None:
                    break
                companion = server.app.state.companions.live[sid].companion
                if companion.turn == "menu":
                    with pytest.raises(CommandFailed) as unknown:
                        await kiosk.call("companion.pick", session_id=sid, activity="opera")
                    assert unknown.value.code == "unknown_activity"
                    await kiosk.call("companion.pick", session_id=sid, activity="cooking")
                elif companion.turn == "rating":
                    await kiosk.call("companion.rate", session_id=sid, rating=4)
                    ratings += 1
                elif companion.turn == "running" and not stopped and companion.running.shown:
                    await kiosk.call("companion.stop_activity", session_id=sid)
                    await kiosk.call("companion.confirm", session_id=sid, stop=True)
                    stopped = True
                else:
                    await server.advance(1.0)
            assert server.app.state.companions.live.get(sid) is None
            await tablet.wait(lambda: tablet.of("session_ended"))
            await kiosk.wait(lambda: kiosk.of("session_ended"))

            updates = tablet.of("q_updated")
            assert ratings == len(updates) >= 2  # C1 asks after every activity
            assert all(u["reward"] == 4.0 for u in updates)
            assert any(not u["completed"] for u in updates)  # the one stopped
            said = [s["text"] for s in tablet.of("subtitle")]
            assert [t for (kind, t) in server.robot.commands if kind == "say"] == said
            assert [s["text"] for s in kiosk.of("subtitle")] == said
            assert not kiosk.of("q_updated")
            assert all("probabilities" not in e for e in kiosk.of("activity_announced"))
            assert tablet.seqs() == list(range(1, len(tablet.seqs()) + 1))

        async with server.app.state.sessionmaker() as db:
            session = await db.get(Session, sid)
            assert session is not None
            assert (session.scenario, session.condition, session.status) == (
                "companion",
                "explicit",
                "completed",
            )
            logged = (
                await db.scalars(select(SessionEvent.seq).where(SessionEvent.session_id == sid))
            ).all()
        assert len(logged) == len(tablet.seqs())

        researcher = await server.token(Role.RESEARCHER)
        async with httpx.AsyncClient(
            base_url=server.url, headers={"Authorization": f"Bearer {researcher}"}
        ) as http:
            report = (await http.get("/api/companion/evaluation")).json()
            table = (await http.get("/api/companion/evaluation", params={"format": "csv"})).text
            forbidden = await http.put(f"/api/participants/{pid}/survey", json={"ratings": {}})
        assert forbidden.status_code == 403  # researchers read; instructors enter the survey
        (person,) = report["participants"]
        assert person["condition"] == "explicit" and person["survey"] == survey
        expected = dict.fromkeys(person["q"], 5.0)
        for u in updates:  # Eq. 3 replayed by hand from the logged rewards
            expected[u["activity"]] += 0.5 * (u["reward"] - expected[u["activity"]])
        assert person["q"] == pytest.approx(expected)
        assert person["scores"]["all"]["rmse"] is not None
        assert report["users"] == {"explicit": 1}
        pooled = report["pooled"]["explicit"]["all"]  # one user: pooled is that user's score
        assert pooled["rmse"] == pytest.approx(person["scores"]["all"]["rmse"])
        assert (
            table.splitlines()[0]
            == "participant_code,condition,activity,category,survey_rating,q_value,updates"
        )
        assert len(table.splitlines()) == 1 + 15


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_q_values_carry_over_and_the_robot_touch_stops(database_url: str) -> None:
    async with running_server(database_url, companion={**SHORT, "user_picks": 0.0}) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(kiosk=True) as kiosk, server.client(robot=True) as robot:
            sid = (await kiosk.call("companion.start", participant_id=pid, condition="implicit"))[
                "session_id"
            ]
            await server.advance(1.0)
            assert (await robot.call("robot.subscribe", session_id=sid))["speaks_for"] == sid
            await robot.call("robot.touch", session_id=sid)
            companion = server.app.state.companions.live[sid].companion
            assert companion.turn == "confirm"
            with pytest.raises(CommandFailed) as refused:
                await kiosk.call("companion.rate", session_id=sid, rating=3)
            assert refused.value.code == "not_asked"
            await kiosk.call("companion.confirm", session_id=sid, stop=False)
            while sid in server.app.state.companions.live:
                await server.advance(5.0)
            learned = companion.learner.q
            assert learned != dict.fromkeys(learned, 5.0)
            second = (
                await kiosk.call("companion.start", participant_id=pid, condition="implicit")
            )["session_id"]
            assert server.app.state.companions.live[second].companion.learner.q == pytest.approx(
                learned
            )


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_only_the_robot_that_speaks_for_a_session_touches_it(database_url: str) -> None:
    """Issue 31: any robot socket's touch paused an unrelated companion session."""
    async with running_server(database_url, companion={**SHORT, "user_picks": 0.0}) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with httpx.AsyncClient(base_url=server.url) as http:
            issued = await http.post(
                "/api/devices/pairing",
                json={"name": "robot by treadmill 3", "role": "robot"},
                headers={"Authorization": f"Bearer {token}"},
            )
            paired = await http.post("/api/devices/pair", json={"code": issued.json()["code"]})
        robot_token = paired.json()["token"]
        async with (
            server.client(kiosk=True) as kiosk,
            server.client(robot=True) as stranger,
            server.client(robot=True) as everyone,
            server.client(device_token=robot_token) as paired_robot,
        ):
            sid = (await kiosk.call("companion.start", participant_id=pid))["session_id"]
            await server.advance(1.0)
            companion = server.app.state.companions.live[sid].companion
            assert (await everyone.call("robot.subscribe"))["speaks_for"] is None
            await stranger.call("robot.subscribe", session_id=sid + 1)  # another session's
            for robot in (stranger, everyone, paired_robot):  # paired, but not for this one
                with pytest.raises(CommandFailed) as refused:
                    await robot.call("robot.touch", session_id=sid)
                assert refused.value.code == "forbidden"
            assert companion.turn != "confirm"  # nothing paused

            assert (await paired_robot.call("robot.subscribe", session_id=sid))["speaks_for"] == sid
            assert (await stranger.call("robot.subscribe", session_id=sid))["speaks_for"] is None
            with pytest.raises(CommandFailed):  # the seat is taken: re-checked at each touch
                await stranger.call("robot.touch", session_id=sid)
        async with server.client(device_token=robot_token) as reconnected:
            await reconnected.call("robot.touch", session_id=sid)  # the device keeps its seat
        assert companion.turn == "confirm"
