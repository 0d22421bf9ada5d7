"""No name in any export (issue 34, item 1; issue 31's first finding): every string an export
carries is scrubbed or is a value the server wrote from a fixed list, a new one fails here, and
no CSV cell is a formula a spreadsheet would run."""

from __future__ import annotations

import csv
import io
import json
import re
import zipfile
from collections.abc import Iterator
from typing import Any

import httpx
from mcap.reader import make_reader
from sqlalchemy import update

from app.auth.models import Role
from app.db import create_engine, create_sessionmaker, transaction
from app.participants.models import Participant
from app.research import load_bundle, scrub
from app.research.datapackage import DATASETS
from tests.sessions.live import running_server

NAME = "Zebedee Quattlebaum"  # S001, renamed before the export
FORMULA = '=HYPERLINK("http://evil.example","help") ' + NAME + " asked for water"
FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")  # what a spreadsheet runs as a formula
CODE = "-S002"  # a code may start with "-": it must read back as it was
NUMBER = re.compile(r"-?[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?")  # a reward of -1: a number


def is_formula(cell: str) -> bool:
    """A cell a spreadsheet would run: a formula start, and not a number (app/kit/cells.py
    leaves numbers alone: a refusal's reward of -1 stays -1)."""
    return cell.startswith(FORMULA_STARTS) and NUMBER.fullmatch(cell) is None


def _strings(value: Any, key: str) -> Iterator[tuple[str, str]]:
    """(the nearest key, the string) for every string in a JSON value."""
    if isinstance(value, str):
        yield key, value
    elif isinstance(value, dict):
        for k, v in value.items():
            yield from _strings(v, k)
    elif isinstance(value, list):
        for v in value:
            yield from _strings(v, key)


def _allowed(event_type: str, key: str) -> bool:
    return (
        key in scrub.FIXED
        or key in scrub.SPOKEN_FIELDS
        or key in scrub.TYPED_FIELDS.get(event_type, ())
        or key in scrub.NAME_FIELDS.get(event_type, ())
        or key == "commands"  # [command, argument] pairs: a `say`'s argument is scrubbed
    )


async def _rename(url: str) -> None:
    engine = create_engine(url)
    async with transaction(create_sessionmaker(engine)) as db:
        await db.execute(
            update(Participant).where(Participant.code == "S001").values(display_name=NAME)
        )
        await db.execute(update(Participant).where(Participant.code == "S002").values(code=CODE))
    await engine.dispose()


async def test_no_export_carries_a_typed_name_and_every_text_field_is_classified(study_url):
    await _rename(study_url)
    async with running_server(study_url) as server:
        instructor = await server.token(Role.INSTRUCTOR)
        researcher = await server.token(Role.RESEARCHER)
        async with server.client(token=instructor) as tablet:
            people = {p["display_name"]: p["id"] for p in await tablet.call("participants.list")}
            stopped = []
            for who, reason in [(NAME, f"{NAME} felt dizzy"), ("Runner 2", FORMULA)]:
                sid = await tablet.call("session.start", participant_id=people[who])
                stopped.append(sid["session_id"])
                await server.advance(3)
                await tablet.call("session.stop", session_id=sid["session_id"], reason=reason)
        headers = {"Authorization": f"Bearer {researcher}"}
        texts: dict[str, str] = {}
        records: dict[str, list[dict[str, Any]]] = {}
        mcaps: list[bytes] = []
        async with httpx.AsyncClient(base_url=server.url, headers=headers, timeout=300) as http:
            for name in DATASETS:
                answer = await http.get(f"/api/export/{name}", params={"format": "csv"})
                texts[f"{name}.csv"] = answer.text
                answer = await http.get(f"/api/export/{name}", params={"format": "jsonl"})
                texts[f"{name}.jsonl"] = answer.text
                records[name] = [json.loads(line) for line in answer.text.splitlines()]
            bundle = (await http.get("/api/export/bundle")).content
            for sid in stopped:
                mcaps.append((await http.get(f"/api/export/sessions/{sid}/mcap")).content)
            texts["fig5.csv"] = (
                await http.get(
                    "/api/research/distributions", params={"by": "participant", "format": "csv"}
                )
            ).text
    with zipfile.ZipFile(io.BytesIO(bundle)) as archive:
        for member in archive.namelist():
            if not member.endswith(".mcap"):
                texts[member] = archive.read(member).decode()
            else:
                mcaps.append(archive.read(member))
    messages = [
        json.loads(m.data)
        for data in mcaps
        for _, _, m in make_reader(io.BytesIO(data)).iter_messages()
    ]
    texts["mcap"] = json.dumps(messages)

    # The name typed into a stop reason, and the participant's, reach no export.
    for where, text in texts.items():
        for part in NAME.split():
            assert part not in text, where
    (ended,) = [r for r in records["sessions"] if r["session_id"] == stopped[0]]
    assert ended["end_reason"] == f"{scrub.NAME_MARK} felt dizzy"
    ends = [r for r in records["events"] if r["type"] == "session_ended"]
    assert f"{scrub.NAME_MARK} felt dizzy" in {json.loads(r["payload"])["reason"] for r in ends}

    # Every string of every export is scrubbed or fixed: a new field fails until it is one.
    unknown: set[str] = set()
    for name, rows in records.items():
        for row in rows:
            for column, value in row.items():
                if column == "payload":
                    payload = json.loads(value)
                    unknown |= {
                        f"{row['type']}.{k}"
                        for k, _ in _strings(payload, "")
                        if not _allowed(row["type"], k)
                    }
                elif (
                    isinstance(value, str)
                    and column not in scrub.TYPED_COLUMNS.get(name, ())
                    and column not in scrub.FIXED
                ):
                    unknown.add(f"{name}.{column}")
    for message in messages:
        unknown |= {
            f"mcap {message['type']}.{k}"
            for k, _ in _strings(message, "")
            if not _allowed(message["type"], k)
        }
    assert not unknown, sorted(unknown)

    # No cell is a formula; the code that starts with "-" and the reason read back as they were.
    for where, text in texts.items():
        if where.endswith(".csv"):
            for row in csv.reader(io.StringIO(text)):
                assert not [cell for cell in row if is_formula(cell)], where
    assert f"'{CODE}," in texts["sessions.csv"] and f"'{CODE}," in texts["fig5.csv"]
    folder = load_bundle(_unzipped(bundle))
    sessions = folder["sessions"]
    assert CODE in set(sessions["participant_code"].astype(str))
    reasons = set(sessions["end_reason"].dropna())
    assert FORMULA.replace(NAME, scrub.NAME_MARK) in reasons


def _unzipped(bundle: bytes) -> Any:
    import tempfile
    from pathlib import Path

    folder = Path(tempfile.mkdtemp(prefix="insitu-scrubbed-"))
    with zipfile.ZipFile(io.BytesIO(bundle)) as archive:
        archive.extractall(folder)
    return folder
