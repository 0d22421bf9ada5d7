"""Issue 17, item 6: exports keep names out field by field, for every name a participant has had.

Renamed participants' old names stay out of the robot's exported words; a participant called
`e` leaves every payload parseable and every other word as it was.
"""

from __future__ import annotations

import csv
import io
import json
import re

import httpx
from sqlalchemy import select

from app.auth.models import Role
from app.research.scrub import NAME_MARK, SPOKEN_FIELDS
from app.sessions.models import SessionEvent
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant


async def _get(server, path: str, token: str, **params) -> httpx.Response:
    async with httpx.AsyncClient(base_url=server.url) as http:
        return await http.get(path, params=params, headers={"Authorization": f"Bearer {token}"})


async def _praised_session(server, tablet, pid: int, times: int = 3) -> int:
    """A session in which the robot praises the participant by name (praise.positive)."""
    sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
    await server.advance(2)
    for _ in range(times):
        await tablet.call("action.initiate", session_id=sid, action_type="reward", style="positive")
        await server.advance(12)  # past the 10 s between actions
    await tablet.call("session.stop", session_id=sid, reason="end of the test")
    return sid


async def _logged(server) -> dict[tuple[int, int], dict]:
    async with server.app.state.sessionmaker() as db:
        events = (await db.scalars(select(SessionEvent))).all()
    return {(e.session_id, e.seq): e.payload for e in events}


def _spoken(payload: dict) -> list[str]:
    said = [payload[k] for k in SPOKEN_FIELDS if isinstance(payload.get(k), str)]
    said += [c[1] for c in payload.get("commands") or [] if c[0] == "say"]
    return said


class TestExportedNames:
    async def test_no_name_a_participant_has_had_appears_in_any_export(self, database_url: str):
        async with running_server(database_url) as server:
            instructor = await server.token(Role.INSTRUCTOR)
            researcher = await server.token(Role.RESEARCHER)
            pid = await make_participant(server, instructor)  # Robin
            async with server.client(token=instructor) as tablet:
                await _praised_session(server, tablet, pid)
                async with httpx.AsyncClient(base_url=server.url) as http:
                    renamed = await http.patch(
                        f"/api/participants/{pid}",
                        json={"display_name": "Samantha"},
                        headers={"Authorization": f"Bearer {instructor}"},
                    )
                assert renamed.status_code == 200, renamed.text
                await _praised_session(server, tablet, pid)
            logged = await _logged(server)
            said = " ".join(t for p in logged.values() for t in _spoken(p))
            assert "Robin" in said and "Samantha" in said  # the robot did say both names

            dictionary = (await _get(server, "/api/export/dictionary", researcher)).json()
            for dataset in dictionary:
                for format in ("csv", "jsonl"):
                    text = (
                        await _get(server, f"/api/export/{dataset}", researcher, format=format)
                    ).text
                    assert "Robin" not in text and "Samantha" not in text, (dataset, format)
            rows = list(
                csv.DictReader(
                    io.StringIO((await _get(server, "/api/export/events", researcher)).text)
                )
            )
            assert len(rows) == len(logged)
            payloads = [json.loads(r["payload"]) for r in rows]  # every one parses
            assert sum(NAME_MARK in t for p in payloads for t in _spoken(p)) >= 2

    async def test_a_participant_called_e_leaves_payloads_parseable_and_words_intact(
        self, database_url: str
    ):
        async with running_server(database_url) as server:
            instructor = await server.token(Role.INSTRUCTOR)
            researcher = await server.token(Role.RESEARCHER)
            pid = await make_participant(server, instructor, display_name="e")
            async with server.client(token=instructor) as tablet:
                await _praised_session(server, tablet, pid, times=4)
            logged = await _logged(server)
            lines = (await _get(server, "/api/export/events", researcher, format="jsonl")).text
            exported = [json.loads(line) for line in lines.splitlines()]
            assert len(exported) == len(logged)
            named = 0
            for row in exported:
                raw = logged[(row["session_id"], row["seq"])]
                clean = json.loads(row["payload"])
                assert set(clean) == set(raw) - {"display_name"}  # no key touched
                for key in set(clean) - {*SPOKEN_FIELDS, "commands", "name"}:
                    assert clean[key] == raw[key], key  # nor any other field
                for before, after in zip(_spoken(raw), _spoken(clean), strict=True):
                    words, kept = before.split(), after.split()
                    assert len(words) == len(kept)
                    for word, new in zip(words, kept, strict=True):
                        if re.fullmatch(r"\W*e\W*", word):
                            assert new == word.replace("e", NAME_MARK)
                            named += 1
                        else:
                            assert new == word  # "Keep", "there", "e-mail"... intact
            assert named >= 1  # the robot did call them by name
