"""The research figures against logged sessions whose numbers are known."""

from __future__ import annotations

import csv
import io
from datetime import UTC, datetime

import pytest
from sqlalchemy import insert, select

from app.auth.models import Role
from app.programme.models import ProgrammeRun
from app.sessions.models import Session, SessionEvent
from tests.research.test_export import get
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

T0 = datetime(2026, 1, 5, 9, tzinfo=UTC)


async def log_session(
    server,
    *,
    participant_id: int,
    condition: str,
    actions: list[tuple[str, str]],
    decisions: list[tuple[str, str]],
    minutes: float,
    threshold: float,
) -> int:
    """A finished session written straight into the log: executed actions and learner answers."""
    async with server.app.state.sessionmaker() as db, db.begin():
        run_id = await db.scalar(select(ProgrammeRun.id).limit(1))
        session = Session(
            participant_id=participant_id,
            programme_run_id=run_id,
            condition=condition,
            status="completed",
            started_at=T0,
            summary={
                "elapsed_s": minutes * 60,
                "threshold": {"style": threshold, "action_type": threshold},
            },
        )
        db.add(session)
        await db.flush()
        rows = []
        for kind, style in actions:
            rows.append(
                ("action_executed", {"action_type": kind, "style": style, "origin": "learner"})
            )
        rows.append(
            ("action_executed", {"action_type": "run", "style": "neutral", "origin": "programme"})
        )
        for outcome, origin in decisions:
            rows.append(
                (
                    "decision",
                    {
                        "action_type": "time",
                        "style": "positive",
                        "origin": origin,
                        "outcome": outcome,
                    },
                )
            )
        await db.execute(
            insert(SessionEvent),
            [
                {"session_id": session.id, "seq": n, "at": T0, "type": kind, "payload": payload}
                for n, (kind, payload) in enumerate(rows, start=1)
            ],
        )
        return session.id


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_distributions_tests_and_curves(database_url: str) -> None:
    async with running_server(database_url) as server:
        instructor = await server.token(Role.INSTRUCTOR)
        researcher = await server.token(Role.RESEARCHER)
        first = await make_participant(server, instructor)
        second = await make_participant(server, instructor, code="T02", display_name="Kim")
        # Robin: 3 x time/positive, 1 x social/challenging in ML-S; Kim: 4 x social/sympathetic.
        await log_session(
            server,
            participant_id=first,
            condition="supervised",
            actions=[("time", "positive")] * 3 + [("social", "challenging")],
            decisions=[("accepted", "learner")] * 3
            + [
                ("refused", "learner"),
                ("not_now", "learner"),
                ("passive_accepted", "learner"),
                ("initiated", "instructor"),
            ],
            minutes=10,
            threshold=0.82,
        )
        await log_session(
            server,
            participant_id=second,
            condition="autonomous",
            actions=[("social", "sympathetic")] * 4,
            decisions=[("autonomous", "learner")] * 4,
            minutes=8,
            threshold=0.9,
        )
        by_condition = (await get(server, "/api/research/distributions", researcher)).json()
        assert by_condition["labels"] == [
            "social/challenging",
            "social/sympathetic",
            "time/positive",
        ]
        supervised = by_condition["groups"]["supervised"]
        assert supervised["total"] == 4  # the run is the programme's, not counted
        assert supervised["distribution"] == {
            "social/challenging": 0.25,
            "social/sympathetic": 0.0,
            "time/positive": 0.75,
        }
        assert by_condition["groups"]["autonomous"]["distribution"]["social/sympathetic"] == 1.0

        by_person = await get(
            server, "/api/research/distributions", researcher, by="participant", format="csv"
        )
        rows = list(csv.DictReader(io.StringIO(by_person.text)))
        assert {"group": "T01", "action": "time/positive", "count": "3", "share": "0.75"} in rows

        compared = (await get(server, "/api/research/compare", researcher, a="T01", b="T02")).json()
        # [[1, 0, 3], [0, 4, 0]]: rows 4, 4, columns 1, 4, 3, N = 8. P(first row a, b, c) =
        # 4! 4! 1! 4! 3! / (8! a! b! c! (1-a)! (4-b)! (3-c)!); the observed (1, 0, 3) gives 1/70,
        # and of the other first rows only (0, 4, 0) is as unlikely (1/70): p = 2/70.
        assert compared["table"] == [[1, 0, 3], [0, 4, 0]]
        assert compared["method"] == "Fisher-Freeman-Halton exact test"
        assert compared["p_value"] == pytest.approx(2 / 70, abs=1e-9)
        assert (
            await get(server, "/api/research/compare", researcher, a="T01", b="X9")
        ).status_code == 404

        points = (await get(server, "/api/research/curves", researcher)).json()
        assert [p["participant_code"] for p in points] == ["T01", "T02"]
        robin = points[0]
        assert (
            robin["suggestions"],
            robin["accepted"],
            robin["refused"],
            robin["not_now"],
            robin["timeouts"],
        ) == (6, 3, 1, 1, 1)
        assert robin["suggestions_per_minute"] == pytest.approx(0.6)  # 6 in 10 minutes
        assert robin["acceptance"] == 0.5 and robin["initiated"] == 1
        assert robin["threshold_style"] == 0.82
        assert points[1]["autonomous"] == 4 and points[1]["suggestions"] == 0

        assert (await get(server, "/api/research/curves", instructor)).status_code == 403
