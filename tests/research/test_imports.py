"""The papers' analyses on files from elsewhere: one server's exports, imported, give that
server's own numbers; uploads are bounded and bad rows refused by line."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import subprocess
import sys
from pathlib import Path

import httpx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app import cli
from app.auth.models import Role
from app.research import imports
from tests.companion.test_evaluation import PHOTOS
from tests.research.test_export import get
from tests.sessions.live import running_server

CLI = (sys.executable, "-m", "app.cli")


def _cli(*args: str) -> dict:
    done = subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=300, check=True)
    return dict(json.loads(done.stdout))


def _command(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    """The command run in this process (`_cli` runs it as its own: ~2.5 s of imports a call),
    what it printed read as the JSON it must be."""
    capsys.readouterr()
    assert cli.main(list(args)) == 0
    return dict(json.loads(capsys.readouterr().out))


async def _post(server, path: str, token: str, body: bytes, **params) -> httpx.Response:
    headers = {"Authorization": f"Bearer {token}", "Content-Type": "text/csv"}
    async with httpx.AsyncClient(base_url=server.url, timeout=60) as http:
        return await http.post(path, content=body, params=params, headers=headers)


async def test_an_events_export_imported_gives_the_servers_own_figures(
    study_url: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    async with running_server(study_url) as server:
        researcher = await server.token(Role.RESEARCHER)
        for fmt in ("csv", "jsonl"):
            exported = await get(server, "/api/export/events", researcher, format=fmt)
            (tmp_path / f"events.{fmt}").write_bytes(exported.content)
        own = {
            by: (await get(server, "/api/research/distributions", researcher, by=by)).json()
            for by in ("condition", "participant")
        }
        fisher = (await get(server, "/api/research/compare", researcher, a="S001", b="S002")).json()
        one = await get(server, "/api/export/events", researcher, participant="S001")
        uploaded = await _post(
            server, "/api/research/distributions", researcher, one.content, by="participant"
        )
        s001 = await get(server, "/api/research/distributions", researcher, by="participant")
    # The simulated study ran ML-S and ML-A: Fig. 4 has both, with actions counted.
    assert set(own["condition"]["groups"]) == {"supervised", "autonomous"}
    assert all(g["total"] > 0 for g in own["condition"]["groups"].values())
    for fmt in ("csv", "jsonl"):
        events = str(tmp_path / f"events.{fmt}")
        command = ("research", "distributions", "--events", events)
        assert _command(capsys, *command) == own["condition"]
        assert _command(capsys, *command, "--by", "both") == own
    compared = _command(
        capsys,
        "research",
        "distributions",
        "--events",
        events,
        "--by",
        "participant",
        "--compare",
        "S001,S002",
    )["compare"]
    assert {k: compared[k] for k in ("p_value", "method", "table", "columns")} == {
        k: fisher[k] for k in ("p_value", "method", "table", "columns")
    }
    # One participant's export over REST: that participant's Fig. 5 group, exactly.
    assert uploaded.status_code == 200, uploaded.text
    assert uploaded.json()["groups"]["S001"]["counts"] == s001.json()["groups"]["S001"]["counts"]


class TestEventsFile:
    def test_only_c25k_sessions_count_and_runs_walks_do_not(self) -> None:
        rows = [
            "session_id,participant_code,seq,at,type,payload\n",
            '1,P1,1,t,session_started,"{""condition"": ""heuristic""}"\n',
            '1,P1,2,t,action_executed,"{""action_type"": ""time"", ""style"": ""positive""}"\n',
            '1,P1,3,t,action_executed,"{""action_type"": ""run"", ""style"": ""neutral""}"\n',
            '1,P1,4,t,state,"{""features"": []}"\n',
            '2,P1,1,t,session_started,"{""scenario"": ""nonogram"", ""name"": ""[name]""}"\n',
            '2,P1,2,t,action_executed,"{""action_type"": ""time"", ""style"": ""positive""}"\n',
        ]
        report = imports.distributions(imports.read_events(rows, jsonl=False), by="condition")
        assert report["groups"] == {
            "heuristic": {
                "counts": {"time/positive": 1},
                "distribution": {"time/positive": 1.0},
                "total": 1,
            }
        }

    def test_a_bad_row_is_refused_with_its_line(self) -> None:
        lines = [
            '{"session_id": 1, "participant_code": "P1", "type": "state", "payload": "{}"}\n',
            "\n",
            '{"session_id": "x", "participant_code": "P1", "type": "action_executed"}\n',
        ]
        with pytest.raises(imports.Refused) as refused:
            list(imports.read_events(lines, jsonl=True))
        assert [line for line, _ in refused.value.problems] == [3]

    def test_a_field_past_the_csv_limit_is_a_bad_row(self) -> None:
        # The limit is the process's (frictionless raises it when imported): set it here.
        before = csv.field_size_limit(1000)
        try:
            lines = ["session_id,participant_code,seq,at,type,payload\n"]
            lines.append(f'1,P1,1,t,state,"{"x" * 1001}"\n')
            with pytest.raises(imports.Refused) as refused:
                list(imports.read_events(lines, jsonl=False))
        finally:
            csv.field_size_limit(before)
        assert refused.value.problems[0][0] == 2 and "not CSV" in refused.value.problems[0][1]

    def test_a_header_past_the_csv_limit_is_refused_on_line_1(self) -> None:
        # The fuzzer's find: one 300 KB field and no newline gave a 500 (csv.Error unhandled).
        before = csv.field_size_limit(1000)
        try:
            with pytest.raises(imports.Refused) as refused:
                imports.read_ratings(["x" * 1001])
        finally:
            csv.field_size_limit(before)
        assert refused.value.problems == [(1, "not CSV: field larger than field limit (1000)")]


class TestTutorFile:
    # Two sessions per condition. Personalised: pre 300, post 200 (improvement 100) and pre 280,
    # post 220 (60); random: pre 250, post 240 (10) and pre 310, post 290 (20). Mann-Whitney U
    # of personalised against random: both of theirs exceed both of random's, U = 4; of the
    # C(4, 2) = 6 ways to split four ranks, only this one and its mirror are as extreme: p = 2/6.
    CSV = "\n".join(
        [
            "session_id,participant_code,condition,phase,index,seconds,extra",
            *(
                f"{sid},P{sid},{condition},{phase},{index},{seconds},x"
                for sid, condition, pre, post in [
                    (1, "personalised", 300, 200),
                    (2, "personalised", 280, 220),
                    (3, "random", 250, 240),
                    (4, "random", 310, 290),
                ]
                for phase, index, seconds in [
                    ("pre", 1, pre),
                    ("interaction", 2, 99),
                    ("post", 3, post),
                    ("post", 4, 1),  # only the first post puzzle counts, as the tutor's summary
                ]
            ),
        ]
    )

    def test_pre_post_by_hand(self) -> None:
        report = imports.tutor(imports.read_puzzles(self.CSV.splitlines(keepends=True)))
        assert [s["improvement_s"] for s in report["sessions"]] == [100, 60, 10, 20]
        assert report["conditions"] == {
            "personalised": {"sessions": 2, "mean_improvement_s": 80.0},
            "random": {"sessions": 2, "mean_improvement_s": 15.0},
        }
        assert report["test"]["u"] == 4.0
        assert report["test"]["p"] == pytest.approx(2 / 6)
        assert report["test"]["method"] == "Mann-Whitney U, exact, two-sided"

    def test_the_command_reads_the_file(self, tmp_path: Path) -> None:
        path = tmp_path / "puzzles.csv"
        path.write_text(self.CSV)
        report = _cli("research", "tutor", "--puzzles", str(path))
        assert report["conditions"]["random"]["mean_improvement_s"] == 15.0


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_uploads_for_researchers(database_url: str) -> None:
    async with running_server(database_url) as server:
        researcher = await server.token(Role.RESEARCHER)
        instructor = await server.token(Role.INSTRUCTOR)
        photos = PHOTOS.read_bytes()
        answer = await _post(server, "/api/research/companion/evaluate", researcher, photos)
        forbidden = await _post(server, "/api/research/companion/evaluate", instructor, photos)
        bad = b"user,condition,activity,survey,q\n1,C1,animals,3,4\n1,C1,animals,3,9\n"
        refused = await _post(server, "/api/research/companion/evaluate", researcher, bad)
        huge = b"user,condition,activity,survey,q\n" + b"1,C1,animals,3,4\n" * 70_000
        too_large = await _post(server, "/api/research/companion/evaluate", researcher, huge)
        tutor = await _post(server, "/api/research/tutor", researcher, TestTutorFile.CSV.encode())
    assert answer.status_code == 200
    assert answer.json()["pooled"]["C1"]["photos"]["spearman"] == pytest.approx(0.826, abs=5e-4)
    assert forbidden.status_code == 403
    assert refused.status_code == 422
    assert refused.json()["detail"] == [
        {"loc": ["body", 3], "msg": "'9' is not between 0 and 5", "type": "bad_row"}
    ]
    assert too_large.status_code == 413  # 1.2 MB against the 1 MiB limit
    assert tutor.json()["test"]["p"] == pytest.approx(2 / 6)


CELLS = st.one_of(
    st.text(max_size=8),
    st.sampled_from(["1e400", "-0", "nan", "5", "animals", "pre", "C1", ""]),
    st.integers().map(str),
)
HEADERS = [
    "user,condition,activity,survey,q",
    "session_id,participant_code,seq,at,type,payload",
    "session_id,participant_code,condition,phase,index,seconds",
]
PAYLOADS = st.one_of(
    st.text(max_size=10),
    st.sampled_from(
        [
            *('{"action_type": "time", "style": "positive"}', '{"condition": []}', "[1]", "{"),
            *('{"scenario": {}}', "[" * 5000, '{"action_type": 1e400}'),
        ]
    ),
)
EVENT_ROWS = st.tuples(
    st.one_of(st.integers(-2, 3).map(str), CELLS),
    CELLS,
    CELLS,
    CELLS,
    st.sampled_from(["session_started", "action_executed", "state"]),
    PAYLOADS,
).map(list)


def _csv(header: str, rows: list[list[str]]) -> list[str]:
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(header.split(","))
    writer.writerows(rows)
    return buffer.getvalue().splitlines(keepends=True)


@settings(max_examples=200, deadline=None)
@given(header=st.sampled_from(HEADERS), rows=st.lists(st.lists(CELLS, max_size=8), max_size=6))
def test_any_table_is_read_or_refused_never_a_crash(header: str, rows: list[list[str]]) -> None:
    """What an upload may hold: every reader gives its rows or a Refused, nothing else."""
    lines = _csv(header, rows)
    for read in (imports.read_ratings, imports.read_puzzles):
        with contextlib.suppress(imports.Refused):
            read(lines)


@settings(max_examples=200, deadline=None)
@given(rows=st.lists(EVENT_ROWS, max_size=6), jsonl=st.lists(st.text(max_size=30), max_size=3))
def test_any_events_file_is_counted_or_refused(rows: list[list[str]], jsonl: list[str]) -> None:
    lines = _csv(HEADERS[1], rows)
    for by in ("condition", "participant"):
        with contextlib.suppress(imports.Refused):
            imports.distributions(imports.read_events(lines, jsonl=False), by=by)
    objects = [
        json.dumps({"session_id": r[0], "participant_code": r[1], "type": r[4], "payload": r[5]})
        for r in rows
    ]
    with contextlib.suppress(imports.Refused):
        imports.distributions(imports.read_events([*objects, *jsonl], jsonl=True), by="condition")
