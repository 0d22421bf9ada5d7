"""Exports for researchers: columns as documented, rows as logged, codes and never names."""

from __future__ import annotations

import csv
import io
import json

import httpx
from sqlalchemy import func, select

from app.auth.models import Role
from app.programme.plan import load_plan
from app.sessions.models import SessionEvent
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant


async def get(server, path: str, token: str | None, **params) -> httpx.Response:
    headers = {} if token is None else {"Authorization": f"Bearer {token}"}
    # 60 s: a bundle on a machine other tests load takes longer than httpx's default 5 s
    async with httpx.AsyncClient(base_url=server.url, timeout=60) as http:
        return await http.get(path, params=params, headers=headers)


async def test_exports_match_the_log_column_by_column(database_url: str):
    async with running_server(database_url) as server:
        instructor = await server.token(Role.INSTRUCTOR)
        researcher = await server.token(Role.RESEARCHER)
        pid = await make_participant(server, instructor)
        async with server.client(token=instructor) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await server.advance(20)
            await tablet.call(
                "action.initiate", session_id=sid, action_type="time", style="positive"
            )
            await server.advance(2)
            await tablet.call("session.stop", session_id=sid, reason="end of the test")

        dictionary = (await get(server, "/api/export/dictionary", researcher)).json()
        events = await get(server, "/api/export/events", researcher, format="csv")
        assert events.status_code == 200
        assert events.headers["content-type"].startswith("text/csv")
        table = list(csv.DictReader(io.StringIO(events.text)))
        assert list(table[0]) == list(dictionary["events"])
        async with server.app.state.sessionmaker() as db:
            logged = await db.scalar(select(func.count()).select_from(SessionEvent))
        assert len(table) == logged
        assert [int(r["seq"]) for r in table] == list(range(1, logged + 1))
        assert {r["participant_code"] for r in table} == {"T01"}
        assert table[0]["type"] == "session_started"
        initiated = [r for r in table if r["type"] == "decision"]
        assert json.loads(initiated[-1]["payload"])["outcome"] == "initiated"
        assert table[-1]["type"] == "session_ended"

        instances = await get(server, "/api/export/instances", researcher, format="jsonl")
        lines = [json.loads(line) for line in instances.text.splitlines()]
        assert list(lines[0]) == list(dictionary["instances"])
        assert {(r["learner"], r["label"], r["reward"]) for r in lines} >= {
            ("style", "positive", 1),
            ("action_type", "time", 1),
        }
        assert all(len(json.loads(r["state"])) == 20 and r["revoked"] is False for r in lines)

        sessions = list(
            csv.DictReader(
                io.StringIO((await get(server, "/api/export/sessions", researcher)).text)
            )
        )
        assert [
            (r["participant_code"], r["week"], r["run"], r["status"], r["end_reason"])
            for r in sessions
        ] == [("T01", "1", "1", "aborted", "end of the test")]
        none = (await get(server, "/api/export/sessions", researcher, condition="heuristic")).text
        assert none.strip() == ",".join(dictionary["sessions"])  # the header and no rows
        other = (await get(server, "/api/export/events", researcher, participant="nobody")).text
        assert len(other.strip().splitlines()) == 1

        programme = list(
            csv.DictReader(
                io.StringIO((await get(server, "/api/export/programme", researcher)).text)
            )
        )
        assert len(programme) == sum(len(r.segments) for r in load_plan())
        assert programme[0] == {
            "week": "1",
            "run": "1",
            "position": "1",
            "segment": "1",
            "kind": "warmup",
            "seconds": "300",
        }

        people = (await get(server, "/api/export/participants", researcher, format="jsonl")).text
        assert json.loads(people.splitlines()[0])["participant_code"] == "T01"
        for dataset in dictionary:
            text = (await get(server, f"/api/export/{dataset}", researcher)).text
            assert "Robin" not in text, dataset  # codes only, never names

        assert (await get(server, "/api/export/events", instructor)).status_code == 403
        assert (await get(server, "/api/export/events", None)).status_code == 401
        assert (await get(server, "/api/export/blood", researcher)).status_code == 422


async def test_one_bundle_holds_every_dataset_and_the_dictionary(database_url: str):
    import zipfile

    async with running_server(database_url) as server:
        instructor = await server.token(Role.INSTRUCTOR)
        researcher = await server.token(Role.RESEARCHER)
        pid = await make_participant(server, instructor)
        async with server.client(token=instructor) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await server.advance(5)
            await tablet.call("session.stop", session_id=sid, reason="end of the test")
        answer = await get(server, "/api/export/bundle", researcher)
        assert answer.status_code == 200
        assert answer.headers["content-type"] == "application/zip"
        assert "insitu-bundle-" in answer.headers["content-disposition"]
        archive = zipfile.ZipFile(io.BytesIO(answer.content))
        dictionary = json.loads(archive.read("dictionary.json"))
        names = set(archive.namelist())
        recordings = {f"recordings/session-{sid}.mcap"}  # one MCAP per session (issue 21)
        assert {f"{d}.csv" for d in dictionary} | {
            "datapackage.json",
            "dictionary.json",
            "README.md",
        } | recordings == names
        for dataset, columns in dictionary.items():
            header = archive.read(f"{dataset}.csv").decode().splitlines()[0]
            assert header == ",".join(columns)
        events = list(csv.DictReader(io.StringIO(archive.read("events.csv").decode())))
        single = await get(server, "/api/export/events", researcher, format="csv")
        assert events == list(csv.DictReader(io.StringIO(single.text)))  # the same rows
        assert "Robin" not in archive.read("events.csv").decode()  # codes only
        assert (await get(server, "/api/export/bundle", instructor)).status_code == 403
