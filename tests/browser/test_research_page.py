"""The researcher's page in Chromium: figures from the log, a test, curves, replay, a download."""

from __future__ import annotations

import pytest
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.browser.test_pages import local_only
from tests.conftest import STAFF
from tests.research.test_figures import log_session
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser


async def log_other_scenarios(server, first: int, second: int, token: str) -> None:
    """A finished nonogram session and a companion session with a survey, straight into the log."""
    from datetime import UTC, datetime

    import httpx
    from sqlalchemy import insert

    from app.scenarios.companion.catalogue import ACTIVITIES
    from app.sessions.models import Session, SessionEvent

    at = datetime(2026, 1, 6, tzinfo=UTC)
    async with server.app.state.sessionmaker() as db, db.begin():
        tutor = Session(
            participant_id=first,
            scenario="nonogram",
            condition="personalised",
            status="completed",
            started_at=at,
            summary={
                "pre_s": 60.0,
                "post_s": 47.5,
                "improvement_s": 12.5,
                "rounds": 9,
                "policy": "thompson",
                "probabilities": [0.3, 0.25, 0.25, 0.2],
                "puzzles": [{"phase": "interaction", "seconds": 70.0}],
            },
        )
        companion = Session(
            participant_id=second,
            scenario="companion",
            condition="explicit",
            status="completed",
            started_at=at,
            summary={"seconds": 1250.0},
        )
        db.add_all([tutor, companion])
        await db.flush()
        updates = [("animals", 5.0), ("noise", 0.0), ("cooking", 4.0), ("sad", 1.0)]
        await db.execute(
            insert(SessionEvent),
            [
                {
                    "session_id": companion.id,
                    "seq": n,
                    "at": at,
                    "type": "q_updated",
                    "payload": {"activity": a, "reward": r},
                }
                for n, (a, r) in enumerate(updates, start=1)
            ],
        )
    survey = {a.name: 3 for a in ACTIVITIES} | {"animals": 5, "noise": 0, "sad": 1, "cooking": 4}
    async with httpx.AsyncClient(base_url=server.url) as http:
        answer = await http.put(
            f"/api/participants/{second}/survey",
            json={"ratings": survey},
            headers={"Authorization": f"Bearer {token}"},
        )
        assert answer.status_code == 204


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_research_page(database_url: str) -> None:
    async with running_server(database_url) as server, async_playwright() as playwright:
        instructor = await server.token(Role.INSTRUCTOR)
        first = await make_participant(server, instructor)
        second = await make_participant(server, instructor, code="T02", display_name="Kim")
        for n in range(3):
            await log_session(
                server,
                participant_id=first,
                condition="supervised",
                actions=[("time", "positive")] * (3 + n) + [("social", "challenging")] * 2,
                decisions=[("accepted", "learner")] * (2 + n)
                + [("refused", "learner"), ("not_now", "learner")],
                minutes=10,
                threshold=0.8 + 0.03 * n,
            )
        await log_session(
            server,
            participant_id=second,
            condition="autonomous",
            actions=[("social", "sympathetic")] * 6 + [("reward", "positive")] * 2,
            decisions=[("autonomous", "learner")] * 8,
            minutes=12,
            threshold=0.9,
        )
        async with server.client(token=instructor) as tablet:  # a live session: instances to replay
            sid = (await tablet.call("session.start", participant_id=second))["session_id"]
            for action in (("time", "positive"), ("reward", "positive"), ("time", "positive")):
                await server.advance(12)
                await tablet.call(
                    "action.initiate", session_id=sid, action_type=action[0], style=action[1]
                )
            await tablet.call("session.stop", session_id=sid)

        await log_other_scenarios(server, first, second, instructor)
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = await browser.new_page(
            viewport={"width": 1280, "height": 800}, accept_downloads=True
        )
        outside: list[str] = []
        local_only(page, server.url, outside)
        SHOTS.mkdir(exist_ok=True)
        await page.goto(f"{server.url}/research")
        email, password = STAFF[Role.RESEARCHER]
        await page.fill("#email", email)
        await page.fill("#password", password)
        await page.click("#login button")
        await expect(page.locator("#dist-chart .u-title")).to_have_text(
            "Normalised action distributions by condition"
        )
        await expect(page.locator("#dist-chart .u-legend")).to_contain_text(
            "autonomous (8 actions)"
        )
        await page.screenshot(path=SHOTS / "research-distributions-1280x800.png")

        await page.click('nav [data-view="compare"]')
        await page.select_option("#cmp-a", "T01")
        await page.select_option("#cmp-b", "T02")
        await page.click("#cmp-go")
        await expect(page.locator("#cmp-result")).to_contain_text("differ (p < 0.01)")
        await expect(page.locator("#cmp-result")).to_contain_text("Fisher-Freeman-Halton")
        await page.screenshot(path=SHOTS / "research-compare-1280x800.png")

        await page.click('nav [data-view="curves"]')
        await page.select_option("#curve-who", "T01")
        await expect(page.locator("#curve-rate .u-title")).to_contain_text("Suggestions per minute")
        await page.screenshot(path=SHOTS / "research-curves-1280x800.png")

        await page.click('nav [data-view="replay"]')
        await page.check("#rp-face")
        await page.click("#rp-go")
        await expect(page.locator("#rp-result")).to_contain_text(
            "KNN without lip_pull, mouth_open agrees"
        )
        await page.screenshot(path=SHOTS / "research-replay-1280x800.png")

        await page.click('nav [data-view="tutor"]')
        await expect(page.locator("#tutor-table")).to_contain_text("personalised")
        await expect(page.locator("#tutor-table")).to_contain_text("12.5")  # 60.0 - 47.5
        # Each person's current probabilities per category, and the policy behind them.
        await expect(page.locator("#tutor-table")).to_contain_text("thompson")
        await expect(page.locator("#tutor-table")).to_contain_text("p(information)")
        await expect(page.locator("#tutor-table")).to_contain_text("30 %")
        await page.screenshot(path=SHOTS / "research-tutor-1280x800.png")
        await page.click('nav [data-view="companion"]')
        await expect(page.locator("#companion-table")).to_contain_text("explicit")
        await expect(page.locator("#companion-table")).to_contain_text("pooled (paper 002)")
        await page.screenshot(path=SHOTS / "research-companion-1280x800.png")

        await page.click('nav [data-view="exports"]')
        async with page.expect_download() as waiting:
            await page.click('[data-download="/api/export/bundle"]')
        download = await waiting.value
        assert download.suggested_filename.startswith("insitu-bundle-")
        await browser.close()
        assert outside == []
