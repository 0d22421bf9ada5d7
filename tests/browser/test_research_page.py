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

        await page.click('nav [data-view="exports"]')
        async with page.expect_download() as waiting:
            await page.click('[data-download="/api/export/bundle"]')
        download = await waiting.value
        assert download.suggested_filename.startswith("insitu-bundle-")
        await browser.close()
        assert outside == []
