"""A robot that dies or hangs mid-session, and a tablet that drops and comes back: nothing lost."""

from __future__ import annotations

from sqlalchemy import select

from app.auth.models import Role
from app.sessions.models import SessionEvent
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant


async def test_a_dead_robot_is_reported_and_the_session_goes_on(database_url: str):
    async with running_server(database_url, robot={"timeout_s": 0.2}) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=sid)
            await server.advance(10)  # the warm-up walk times out and runs on a live robot
            assert ("say", tablet.of("subtitle")[0]["text"]) in server.robot.commands

            server.robot.broken = True
            await tablet.call(
                "action.initiate", session_id=sid, action_type="time", style="positive"
            )
            error = await tablet.wait(lambda: tablet.of("robot_error"))
            assert "robot is not responding" in error[0]["message"]
            await server.advance(2)
            state = tablet.of("state")[-1]
            assert state["robot"]["online"] is False
            decided = [d["outcome"] for d in tablet.of("decision")]
            assert decided[-1] == "initiated"  # logged and trained on all the same

            server.robot.broken, server.robot.hanging = False, True
            await tablet.call(
                "action.initiate", session_id=sid, action_type="reward", style="positive"
            )
            timed_out = await tablet.wait(
                lambda: len(tablet.of("robot_error")) >= 2 and tablet.of("robot_error")
            )
            assert "timed out after 0.2 s" in timed_out[1]["message"]

            server.robot.hanging = False
            before = len(server.robot.commands)
            await tablet.call(
                "action.initiate", session_id=sid, action_type="time", style="sympathetic"
            )
            await tablet.wait(lambda: tablet.of("robot_online"))
            assert len(server.robot.commands) > before
            await server.advance(2)
            assert tablet.of("state")[-1]["robot"]["online"] is True
            ticks = len(tablet.of("state"))
            await server.advance(30)
            await tablet.wait(lambda: len(tablet.of("state")) >= ticks + 60)


async def test_a_tablet_that_reconnects_gets_exactly_what_it_missed(database_url: str):
    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as first:
            sid = (await first.call("session.start", participant_id=pid))["session_id"]
            await first.call("session.subscribe", session_id=sid)
            await server.advance(20)
            await first.wait(lambda: len(first.of("state")) >= 39)
            seen = first.seqs()
        last = seen[-1]
        assert seen == list(range(1, last + 1))

        await server.advance(60)  # the tablet is away: suggestions, states, a task action
        async with server.client(token=token) as second:
            replay = await second.call("session.subscribe", session_id=sid, after_seq=last)
            async with server.app.state.sessionmaker() as db:
                logged = (
                    await db.scalars(
                        select(SessionEvent.seq)
                        .where(SessionEvent.session_id == sid, SessionEvent.seq > last)
                        .order_by(SessionEvent.seq)
                    )
                ).all()
            assert replay["replayed"] == len(logged) > 100
            await second.wait(lambda: len(second.events) >= len(logged))
            assert second.seqs()[: len(logged)] == list(logged)
            await server.advance(5)
            await second.wait(lambda: second.seqs()[-1] > logged[-1] + 5)
            seqs = second.seqs()
            assert seqs == list(
                range(last + 1, seqs[-1] + 1)
            )  # no gap, no repeat, live after replay


async def test_two_sessions_run_side_by_side_in_one_server(database_url: str):
    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        first = await make_participant(server, token)
        second = await make_participant(server, token, code="T02", display_name="Kim")
        async with server.client(token=token) as tablet:
            a = (await tablet.call("session.start", participant_id=first))["session_id"]
            b = await tablet.call("session.start", participant_id=second, week=5, run=3)
            listed = await tablet.call("sessions.list")
            assert {(s["session_id"], s["week"], s["run"]) for s in listed} == {
                (a, 1, 1),
                (b["session_id"], 5, 3),
            }
            await tablet.call("session.subscribe", session_id=a)
            await tablet.call("session.subscribe", session_id=b["session_id"])
            await server.advance(10)
            await tablet.wait(lambda: len(tablet.of("state")) >= 38)
            by_session = {}
            for message in tablet.events:
                by_session.setdefault(message["event"]["session_id"], []).append(message["seq"])
            for seqs in by_session.values():
                assert seqs == list(range(1, len(seqs) + 1))  # each session has its own seq
            await tablet.call("session.stop", session_id=a, reason="participant felt unwell")
            ended = await tablet.wait(lambda: tablet.of("session_ended"))
            assert (ended[0]["status"], ended[0]["reason"]) == (
                "aborted",
                "participant felt unwell",
            )
            assert [s["session_id"] for s in await tablet.call("sessions.list")] == [
                b["session_id"]
            ]
