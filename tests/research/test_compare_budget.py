"""Issue 17, item 14: the analyses cannot stall the server.

The Freeman-Halton enumeration visits only the tables that exist (column by column within the
remaining row total), Monte Carlo is SciPy's, and `/api/research/compare` runs the test in a
worker thread within a time budget while the event loop goes on ticking.
"""

from __future__ import annotations

import asyncio
import math
import random
import time
from collections.abc import Iterator

import httpx
import pytest

from app.auth.models import Role
from app.kit import statistics as analysis
from app.kit.statistics import TooLong, compare_counts
from app.research import analyses, figures
from tests.conftest import sign_in

# One action against five of 30 each took 6.6 s before; two against eight of 100 did not end.
SLOW_BEFORE = {
    "one against five of 30": ({"x0": 1, "x1": 1}, {f"x{i}": 30 for i in range(5)}),
    "two against eight of 100": ({"x0": 1, "x1": 1}, {f"x{i}": 100 for i in range(8)}),
}


def _first_rows(total: int, columns: list[int]) -> Iterator[tuple[int, ...]]:
    if not columns:
        if total == 0:
            yield ()
        return
    for a in range(min(total, columns[0]) + 1):
        for rest in _first_rows(total - a, columns[1:]):
            yield (a, *rest)


def _reference_p(a: dict[str, int], b: dict[str, int]) -> float:
    """Freeman-Halton by the hypergeometric formula, P = prod C(c_j, a_j) / C(n, r1), summing
    every table at most as probable as the observed one (written apart from the code)."""
    names = sorted(n for n in set(a) | set(b) if a.get(n, 0) + b.get(n, 0))
    first = tuple(a.get(n, 0) for n in names)
    columns = [a.get(n, 0) + b.get(n, 0) for n in names]
    r1, n = sum(first), sum(columns)

    def p(row: tuple[int, ...]) -> float:
        return math.prod(math.comb(c, x) for c, x in zip(columns, row, strict=True)) / math.comb(
            n, r1
        )

    observed = p(first)
    return sum(q for row in _first_rows(r1, columns) if (q := p(row)) <= observed * (1 + 1e-7))


class TestTheEnumeration:
    def test_it_agrees_with_the_hypergeometric_formula_on_random_tables(self):
        rng = random.Random(17)
        for _ in range(40):
            k = rng.randint(3, 5)
            a = {f"x{i}": rng.randint(0, 6) for i in range(k)}
            b = {f"x{i}": rng.randint(0, 6) for i in range(k)}
            if sum(a.values()) == 0 or sum(b.values()) == 0:
                continue
            result = compare_counts(a, b)
            if "exact" in result.method:
                assert result.p_value == pytest.approx(_reference_p(a, b), rel=1e-9)

    @pytest.mark.parametrize("case", list(SLOW_BEFORE))
    def test_tables_that_stalled_before_are_exact_and_answer_within_a_second(self, case: str):
        a, b = SLOW_BEFORE[case]
        started = time.monotonic()
        result = compare_counts(a, b, deadline=started + 1.0)
        assert result.method == "Fisher-Freeman-Halton exact test"
        assert result.p_value == pytest.approx(_reference_p(a, b), rel=1e-9)
        assert time.monotonic() - started < 1.0

    def test_large_tables_go_to_scipys_monte_carlo_seeded(self):
        a = {f"x{i}": 100 for i in range(8)}
        b = {f"x{i}": 50 + 10 * i for i in range(8)}
        result = compare_counts(a, b, seed=3, deadline=time.monotonic() + 5.0)
        assert "Monte Carlo" in result.method and result.p_value < 0.01
        assert compare_counts(a, b, seed=3).p_value == result.p_value

    def test_a_test_past_its_deadline_stops(self):
        a, b = SLOW_BEFORE["two against eight of 100"]
        with pytest.raises(TooLong):
            compare_counts(a, b, deadline=time.monotonic() - 1.0)


async def _lag_while(request: asyncio.Task[httpx.Response]) -> float:
    """The worst delay of a 10 ms timer on the event loop until the request is answered."""
    loop = asyncio.get_running_loop()
    worst = 0.0
    while not request.done():
        before = loop.time()
        await asyncio.sleep(0.01)
        worst = max(worst, loop.time() - before - 0.01)
    return worst


def _busy(seconds: float, deadline: float | None = None) -> None:
    """Pure Python work that holds the GIL as an enumeration does, checking the deadline."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        sum(range(1000))
        if deadline is not None and time.monotonic() > deadline:
            raise TooLong("past the budget")


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
class TestTheEndpoint:
    async def test_the_loop_keeps_ticking_while_a_slow_test_runs(
        self, client: httpx.AsyncClient, monkeypatch: pytest.MonkeyPatch
    ):
        headers = await sign_in(client, Role.RESEARCHER)

        async def counts(db, *, by):
            return {"A": {"x": 1, "y": 2, "z": 3}, "B": {"x": 3, "y": 2, "z": 1}}

        def slow(a, b, *, deadline=None, seed=0):
            _busy(1.0, deadline)
            return analysis.compare_counts(a, b)

        monkeypatch.setattr(figures, "action_counts", counts)
        monkeypatch.setattr(analyses, "compare_counts", slow)
        started = time.monotonic()
        request = asyncio.create_task(
            client.get("/api/research/compare", params={"a": "A", "b": "B"}, headers=headers)
        )
        lag = await _lag_while(request)
        answer = request.result()
        assert answer.status_code == 200 and answer.json()["p_value"] > 0
        assert time.monotonic() - started >= 1.0
        # On the loop, the 1 s test would delay the timer by 1 s; in a thread, by a few GIL
        # switch intervals (5 ms each).
        assert lag < 0.25, lag

    async def test_a_test_past_the_budget_answers_503(
        self, client: httpx.AsyncClient, monkeypatch: pytest.MonkeyPatch
    ):
        headers = await sign_in(client, Role.RESEARCHER)

        async def counts(db, *, by):
            return {"A": {"x": 1, "y": 2, "z": 3}, "B": {"x": 3, "y": 2, "z": 1}}

        def endless(a, b, *, deadline=None, seed=0):
            _busy(30.0, deadline)
            raise AssertionError("the deadline did not stop it")

        monkeypatch.setattr(figures, "action_counts", counts)
        monkeypatch.setattr(analyses, "compare_counts", endless)
        monkeypatch.setattr(analyses, "COMPARE_BUDGET_S", 0.3)
        started = time.monotonic()
        answer = await client.get(
            "/api/research/compare", params={"a": "A", "b": "B"}, headers=headers
        )
        assert answer.status_code == 503
        assert "longer than 0.3 s" in answer.json()["detail"]
        assert time.monotonic() - started < 2.0
