"""Studies: paper 000's schedule (Table IV), enrolment, the kiosk starting the right condition."""

from __future__ import annotations

import asyncio
import csv
import io

import httpx
import pytest

from app.auth.models import Role
from app.studies.schedule import paper_000
from tests.conftest import sign_in
from tests.sessions.live import CommandFailed, running_server
from tests.sessions.test_session_protocol import make_participant
from tests.test_participants import participant

H, S, A = "heuristic", "supervised", "autonomous"


class TestSchedule:
    def test_table_iv(self) -> None:
        # Table IV: 1-8 H and IML-S alternating, 9-22 IML-S, 23-24 IML-A, 25 H, 26-27 IML-A
        assert paper_000() == [H, S] * 4 + [S] * 14 + [A, A, H, A, A]

    def test_counterbalanced(self) -> None:
        assert paper_000(heuristic_first=False)[:8] == [S, H] * 4
        assert paper_000(heuristic_first=False)[8:] == paper_000()[8:]

    def test_shorter_studies_keep_every_phase(self) -> None:
        short = paper_000(sessions=12, phase3=3)
        assert short == [H, S] * 4 + [S] + [A, A, H]
        with pytest.raises(ValueError):
            paper_000(sessions=10)
        with pytest.raises(ValueError, match="at least 14 sessions"):
            paper_000(sessions=13)


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
class TestEnrolmentInput:
    async def _enrol(self, client: httpx.AsyncClient, body: dict) -> httpx.Response:
        researcher = await sign_in(client, Role.RESEARCHER)
        instructor = await sign_in(client, Role.INSTRUCTOR)
        made = await client.post("/api/participants", json=participant(), headers=instructor)
        study = await client.post("/api/studies", json={"name": "short"}, headers=researcher)
        return await client.put(
            f"/api/studies/{study.json()['id']}/participants/{made.json()['id']}",
            json=body,
            headers=researcher,
        )

    async def test_too_few_sessions_for_the_protocol_is_a_422_naming_the_minimum(
        self, client: httpx.AsyncClient
    ) -> None:
        # 8 (phase 1) + 1 (phase 2) + 5 (phase 3, Table IV's 23-27) = 14; 12 was a 500
        answer = await self._enrol(client, {"protocol": "paper_000", "sessions": 12})
        assert answer.status_code == 422, answer.text
        assert answer.json()["detail"][0]["ctx"] == {"ge": 14}

    async def test_enrolments_sent_at_once_are_one_enrolment(
        self, client: httpx.AsyncClient
    ) -> None:
        # both found no enrolment, both inserted: the second a 500 on PostgreSQL
        researcher = await sign_in(client, Role.RESEARCHER)
        instructor = await sign_in(client, Role.INSTRUCTOR)
        made = await client.post("/api/participants", json=participant(), headers=instructor)
        study = (await client.post("/api/studies", json={"name": "x"}, headers=researcher)).json()
        url = f"/api/studies/{study['id']}/participants/{made.json()['id']}"
        answers = await asyncio.gather(
            *(client.put(url, json={"label": f"robot {n}"}, headers=researcher) for n in range(4))
        )
        assert [a.status_code for a in answers] == [200] * 4
        detail = (await client.get(f"/api/studies/{study['id']}", headers=researcher)).json()
        assert len(detail["participants"]) == 1

    async def test_the_shortest_protocol_keeps_every_phase(self, client: httpx.AsyncClient) -> None:
        answer = await self._enrol(client, {"protocol": "paper_000", "sessions": 14})
        assert answer.status_code == 200, answer.text
        assert answer.json()["schedule"] == [H, S] * 4 + [S] + [A, A, H, A, A]


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_the_kiosk_starts_each_participants_scheduled_condition(database_url: str) -> None:
    async with running_server(database_url) as server:
        instructor = await server.token(Role.INSTRUCTOR)
        researcher = await server.token(Role.RESEARCHER)
        first = await make_participant(server, instructor)
        second = await make_participant(server, instructor, code="T02", display_name="Kim")
        async with httpx.AsyncClient(
            base_url=server.url, headers={"Authorization": f"Bearer {researcher}"}
        ) as http:
            made = await http.post("/api/studies", json={"name": "C25K 2027", "description": "x"})
            assert made.status_code == 201
            study = made.json()["id"]
            assert (await http.post("/api/studies", json={"name": "C25K 2027"})).status_code == 409
            one = await http.put(
                f"/api/studies/{study}/participants/{first}", json={"label": "orange"}
            )
            two = await http.put(
                f"/api/studies/{study}/participants/{second}",
                json={"heuristic_first": False, "label": "purple"},
            )
            assert one.json()["next_condition"] == H and two.json()["next_condition"] == S
            bad = await http.put(
                f"/api/studies/{study}/participants/{first}", json={"schedule": ["dancing"]}
            )
            assert bad.status_code == 422
        async with httpx.AsyncClient(
            base_url=server.url, headers={"Authorization": f"Bearer {instructor}"}
        ) as http:
            refused = await http.post("/api/studies", json={"name": "mine"})
            assert refused.status_code == 403  # researchers set studies up

        async with server.client(kiosk=True) as kiosk:
            started = await kiosk.call("session.start", participant_id=first)
            assert started["condition"] == H
            other = await kiosk.call("session.start", participant_id=second)
            assert other["condition"] == S
        runners = server.app.state.engine.live
        assert runners[started["session_id"]].coach.condition.value == H

        async with httpx.AsyncClient(
            base_url=server.url, headers={"Authorization": f"Bearer {researcher}"}
        ) as http:
            detail = (await http.get(f"/api/studies/{study}")).json()
            assert [p["label"] for p in detail["participants"]] == ["orange", "purple"]
            assert detail["participants"][0]["schedule"][:2] == [H, S]
            exported = await http.get("/api/export/sessions", params={"study": study})
            rows = list(csv.DictReader(io.StringIO(exported.text)))
            assert sorted(r["condition"] for r in rows) == [H, S]
            assert {r["study_id"] for r in rows} == {str(study)}
            none = await http.get("/api/export/sessions", params={"study": study + 1})
            assert len(none.text.strip().splitlines()) == 1  # the header alone


async def test_a_finished_schedule_is_refused(database_url: str) -> None:
    async with running_server(database_url) as server:
        instructor = await server.token(Role.INSTRUCTOR)
        researcher = await server.token(Role.RESEARCHER)
        pid = await make_participant(server, instructor)
        async with httpx.AsyncClient(
            base_url=server.url, headers={"Authorization": f"Bearer {researcher}"}
        ) as http:
            study = (await http.post("/api/studies", json={"name": "one run"})).json()["id"]
            empty = await http.put(
                f"/api/studies/{study}/participants/{pid}", json={"schedule": []}
            )
            assert empty.status_code == 422
            answer = await http.put(
                f"/api/studies/{study}/participants/{pid}", json={"schedule": [A]}
            )
            assert answer.json()["next_condition"] == A
        async with server.client(kiosk=True) as kiosk:
            started = await kiosk.call("session.start", participant_id=pid)
            assert started["condition"] == A
            await server.advance(1)
        runner = server.app.state.engine.live[started["session_id"]]
        from app.scenarios.c25k import control

        await control.stop(runner, "done")
        async with server.app.state.sessionmaker() as db, db.begin():
            from app.participants.models import Participant

            participant = await db.get(Participant, pid)
            participant.runs_completed = 1
        async with server.client(kiosk=True) as kiosk:
            with pytest.raises(CommandFailed) as done:
                await kiosk.call("session.start", participant_id=pid)
            assert done.value.code == "schedule_complete"
