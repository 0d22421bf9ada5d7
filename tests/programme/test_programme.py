"""The Couch-to-5K programme: the plan expanded to the second, and GET /api/programme."""

from __future__ import annotations

import httpx
import pytest
from fastapi import FastAPI

from app.main import create_app
from app.programme.plan import load_plan
from tests.conftest import make_settings

# The NHS table, written out by hand in seconds: (run, walk) pairs or explicit lists.
R, W = "run", "walk"


def _repeat(times: int, *pairs: tuple[str, int]) -> list[tuple[str, int]]:
    return list(pairs) * times


WEEK_MAIN_SETS: dict[tuple[int, int], list[tuple[str, int]]] = {}
for run in (1, 2, 3):
    WEEK_MAIN_SETS[(1, run)] = _repeat(8, (R, 60), (W, 90))
    WEEK_MAIN_SETS[(2, run)] = _repeat(6, (R, 90), (W, 120))
    WEEK_MAIN_SETS[(3, run)] = _repeat(2, (R, 90), (W, 90), (R, 180), (W, 180))
    WEEK_MAIN_SETS[(4, run)] = [(R, 180), (W, 90), (R, 300), (W, 150), (R, 180), (W, 90), (R, 300)]
    WEEK_MAIN_SETS[(7, run)] = [(R, 1500)]
    WEEK_MAIN_SETS[(8, run)] = [(R, 1680)]
    WEEK_MAIN_SETS[(9, run)] = [(R, 1800)]
WEEK_MAIN_SETS[(5, 1)] = [(R, 300), (W, 180), (R, 300), (W, 180), (R, 300)]
WEEK_MAIN_SETS[(5, 2)] = [(R, 480), (W, 300), (R, 480)]
WEEK_MAIN_SETS[(5, 3)] = [(R, 1200)]
WEEK_MAIN_SETS[(6, 1)] = [(R, 300), (W, 180), (R, 480), (W, 180), (R, 300)]
WEEK_MAIN_SETS[(6, 2)] = [(R, 600), (W, 180), (R, 600)]
WEEK_MAIN_SETS[(6, 3)] = [(R, 1500)]


def expected(week: int, run: int, *, cooldown: bool = True) -> list[dict[str, object]]:
    segments = [("warmup", 300), *WEEK_MAIN_SETS[(week, run)]]
    if cooldown:
        segments.append(("cooldown", 300))
    return [{"kind": kind, "seconds": seconds} for kind, seconds in segments]


class TestPlan:
    def test_the_plan_has_nine_weeks_of_three_runs_in_programme_order(self):
        plan = load_plan()
        assert [(r.week, r.run) for r in plan] == [(w, r) for w in range(1, 10) for r in (1, 2, 3)]
        assert [r.position for r in plan] == list(range(1, 28))

    @pytest.mark.parametrize("week_run", sorted(WEEK_MAIN_SETS))
    def test_each_run_matches_the_nhs_table_to_the_second(self, week_run: tuple[int, int]):
        planned = {(r.week, r.run): r for r in load_plan()}[week_run]
        got = [{"kind": s.kind, "seconds": s.seconds} for s in planned.segments]
        assert got == expected(*week_run)

    def test_week_one_lasts_thirty_minutes_with_warm_up_and_cool_down(self):
        # 5 + 8 x (1 + 1.5) + 5 = 30 minutes.
        first = load_plan()[0]
        assert sum(s.seconds for s in first.segments) == 30 * 60

    def test_week_nine_is_a_thirty_minute_run_between_the_walks(self):
        last = load_plan()[-1]
        assert [(s.kind, s.seconds) for s in last.segments] == [
            ("warmup", 300),
            ("run", 1800),
            ("cooldown", 300),
        ]


class TestProgrammeApi:
    async def test_get_programme_returns_the_27_runs_without_signing_in(
        self, client: httpx.AsyncClient
    ):
        answer = await client.get("/api/programme")
        assert answer.status_code == 200
        runs = answer.json()
        assert len(runs) == 27
        for served in runs:
            assert served["segments"] == expected(served["week"], served["run"])
            assert served["total_seconds"] == sum(s["seconds"] for s in served["segments"])

    async def test_one_run_by_week_and_number(self, client: httpx.AsyncClient):
        answer = await client.get("/api/programme/5/2")
        assert answer.status_code == 200
        assert answer.json()["segments"] == expected(5, 2)

    async def test_an_unknown_run_is_404(self, client: httpx.AsyncClient):
        answer = await client.get("/api/programme/10/1")
        assert answer.status_code == 404
        assert "week 10" in answer.json()["detail"]

    async def test_the_cool_down_walk_is_left_out_when_the_setting_says_so(
        self, app: FastAPI, database_url: str
    ):
        settings = make_settings(database_url, programme={"include_cooldown": False})
        without = create_app(settings)
        transport = httpx.ASGITransport(app=without)
        async with httpx.AsyncClient(transport=transport, base_url="http://insitu.test") as http:
            runs = (await http.get("/api/programme")).json()
        await without.state.database.dispose()
        assert runs[0]["segments"] == expected(1, 1, cooldown=False)
        assert runs[0]["total_seconds"] == 25 * 60
        assert all(s["kind"] != "cooldown" for r in runs for s in r["segments"])
