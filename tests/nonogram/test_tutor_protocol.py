"""The nonogram tutor over websockets on the simulated clock: kiosk, staff, robot, log, export."""

from __future__ import annotations

import csv
import io
from typing import Any

import httpx
import pytest
from sqlalchemy import select

from app.auth.models import Role
from app.scenarios.nonogram.puzzles import FILLED
from app.sessions.models import Session, SessionEvent
from tests.sessions.live import CommandFailed, Server, running_server
from tests.sessions.test_session_protocol import make_participant

SMALL = {
    "pre_level": "easy",
    "interaction": ["easy", "easy"],
    "post_level": "easy",
    "policy": "exp3",  # these tests pin the paper's Exp3 (Thompson has its own)
}


async def solve_open_puzzle(server: Server, kiosk: Any, session_id: int, *, gap_s: float) -> None:
    """Fill the open puzzle's black cells as the kiosk would, `gap_s` of simulated time apart."""
    tutor = server.app.state.tutors.live[session_id].tutor
    index, puzzle = tutor.index, tutor.puzzle
    for r, row in enumerate(puzzle.solution):
        for c, black in enumerate(row):
            if black and tutor.index == index and tutor.board[r][c] != FILLED:
                await server.advance(gap_s)
                await kiosk.call(
                    "nonogram.move", session_id=session_id, row=r, column=c, mark="fill"
                )


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_a_whole_protocol_from_the_kiosk(database_url: str) -> None:
    async with running_server(database_url, nonogram=SMALL) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(kiosk=True) as kiosk, server.client(token=token) as tablet:
            view = await kiosk.call("nonogram.start", participant_id=pid)
            sid = view["session_id"]
            assert view["phase"] == "pre" and view["of"] == 4
            assert "solution" not in view["puzzle"]
            await kiosk.call("session.subscribe", session_id=sid, after_seq=0)
            await tablet.call("session.subscribe", session_id=sid, after_seq=0)

            # Bad input is refused and leaves the session as it was.
            with pytest.raises(CommandFailed) as refused:
                await kiosk.call("nonogram.move", session_id=sid, row=9, column=0, mark="fill")
            assert refused.value.code == "invalid_move"
            with pytest.raises(CommandFailed) as malformed:
                await kiosk.call("nonogram.move", session_id=sid, row=0, column=0, mark="paint")
            assert malformed.value.code == "invalid_format"
            with pytest.raises(CommandFailed) as unknown:
                await kiosk.call("nonogram.move", session_id=sid + 99, row=0, column=0, mark="fill")
            assert unknown.value.code == "not_found"

            await solve_open_puzzle(server, kiosk, sid, gap_s=2.0)  # pre-interaction, alone
            # With the robot: a long pause is difficulty; the robot acts (or the tree says why not).
            for _ in range(3):
                await server.advance(25.0)
            await tablet.wait(lambda: tablet.of("difficulty"))
            for _ in range(2):
                await solve_open_puzzle(server, kiosk, sid, gap_s=1.0)
            await solve_open_puzzle(server, kiosk, sid, gap_s=1.5)  # post-interaction, alone
            await tablet.wait(lambda: tablet.of("session_ended"))
            await kiosk.wait(lambda: kiosk.of("session_ended"))

            decisions = tablet.of("support_given") + tablet.of("support_declined")
            assert decisions, "a 75 s pause must bring the robot in"
            assert all(d["probabilities"] for d in decisions)
            said = [s["text"] for s in tablet.of("subtitle")]
            assert [t for (kind, t) in server.robot.commands if kind == "say"] == said
            # The kiosk sees the board and the robot's words, never correctness or the learner.
            assert kiosk.of("move") and all("correct" not in m for m in kiosk.of("move"))
            assert not kiosk.of("support_given") and not kiosk.of("difficulty")
            assert [s["text"] for s in kiosk.of("subtitle")] == said
            assert "summary" not in kiosk.of("session_ended")[0]
            assert tablet.seqs() == list(range(1, len(tablet.seqs()) + 1))

        async with server.app.state.sessionmaker() as db:
            session = await db.get(Session, sid)
            assert session is not None
            assert (session.scenario, session.status, session.condition) == (
                "nonogram",
                "completed",
                "personalised",
            )
            logged = (
                await db.scalars(
                    select(SessionEvent.type)
                    .where(SessionEvent.session_id == sid)
                    .order_by(SessionEvent.seq)
                )
            ).all()
        assert len(logged) == len(tablet.seqs())  # everything told was committed first
        assert logged.count("puzzle_solved") == 4

        researcher = await server.token(Role.RESEARCHER)
        async with httpx.AsyncClient(base_url=server.url) as http:
            answer = await http.get(
                "/api/export/puzzles", headers={"Authorization": f"Bearer {researcher}"}
            )
        assert answer.status_code == 200
        rows = list(csv.DictReader(io.StringIO(answer.text)))
        assert [r["phase"] for r in rows] == ["pre", "interaction", "interaction", "post"]
        solved = tablet.of("puzzle_solved")
        assert [float(r["seconds"]) for r in rows] == [e["seconds"] for e in solved]
        assert {r["condition"] for r in rows} == {"personalised"}


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_exp3_carries_over_to_the_next_session_from_the_log(database_url: str) -> None:
    async with running_server(database_url, nonogram=SMALL) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(kiosk=True) as kiosk:
            sid = (await kiosk.call("nonogram.start", participant_id=pid))["session_id"]
            await solve_open_puzzle(server, kiosk, sid, gap_s=2.0)
            while server.app.state.tutors.live.get(sid) is not None:
                await server.advance(25.0)
                if sid in server.app.state.tutors.live:
                    await solve_open_puzzle(server, kiosk, sid, gap_s=1.0)
            async with server.app.state.sessionmaker() as db:
                ended = await db.get(Session, sid)
                assert ended is not None and ended.summary is not None
            assert ended.summary["rounds"] > 0  # Exp3 learned from the supports it gave
            learned = ended.summary["probabilities"]
            assert learned != pytest.approx([0.25] * 4)
            with pytest.raises(CommandFailed):
                await kiosk.call("nonogram.move", session_id=sid, row=0, column=0, mark="fill")
            second = (await kiosk.call("nonogram.start", participant_id=pid))["session_id"]
            again = server.app.state.tutors.live[second].tutor.learner.probabilities()
            assert again == pytest.approx(learned)
            with pytest.raises(CommandFailed) as busy:
                await kiosk.call("nonogram.start", participant_id=pid)
            assert busy.value.code == "already_running"
            with pytest.raises(CommandFailed) as running:  # nor a treadmill run meanwhile
                await kiosk.call("session.start", participant_id=pid)
            assert running.value.code == "already_running"


async def test_thompson_carries_over_to_the_next_session_from_the_log(database_url: str) -> None:
    settings = {**SMALL, "policy": "thompson"}
    async with running_server(database_url, nonogram=settings) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(kiosk=True) as kiosk:
            sid = (await kiosk.call("nonogram.start", participant_id=pid))["session_id"]
            await solve_open_puzzle(server, kiosk, sid, gap_s=2.0)
            while server.app.state.tutors.live.get(sid) is not None:
                await server.advance(25.0)
                if sid in server.app.state.tutors.live:
                    await solve_open_puzzle(server, kiosk, sid, gap_s=1.0)
            async with server.app.state.sessionmaker() as db:
                ended = await db.get(Session, sid)
                assert ended is not None and ended.summary is not None
            assert ended.summary["policy"] == "thompson" and ended.summary["rounds"] > 0
            learned = ended.summary["probabilities"]
            assert learned != pytest.approx([0.25] * 4)
            second = (await kiosk.call("nonogram.start", participant_id=pid))["session_id"]
            again = server.app.state.tutors.live[second].tutor.learner
            assert again.rounds == ended.summary["rounds"]
            assert again.probabilities() == pytest.approx(learned)
