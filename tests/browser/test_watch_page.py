"""The tablet watches the other scenarios: a nonogram session's feed, and stopping it."""

from __future__ import annotations

import pytest
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.conftest import STAFF
from tests.nonogram.test_tutor_protocol import SMALL, solve_open_puzzle
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_watching_a_nonogram_session_from_the_tablet(database_url: str) -> None:
    async with (
        running_server(database_url, nonogram=SMALL) as server,
        async_playwright() as playwright,
    ):
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        tablet = await browser.new_page(viewport={"width": 1280, "height": 800})
        await tablet.goto(f"{server.url}/teach")
        email, password = STAFF[Role.INSTRUCTOR]
        await tablet.fill("#email", email)
        await tablet.fill("#password", password)
        await tablet.click("#login button")
        async with server.client(kiosk=True) as kiosk:
            sid = (await kiosk.call("nonogram.start", participant_id=pid))["session_id"]
            await expect(tablet.locator("#tabs button")).to_have_text(
                "Robin puzzles",
                timeout=8000,  # the name, and under it what the session is
            )
            await expect(tablet.locator("#watch-feed")).to_contain_text("Puzzle 1 of 4 (pre)")
            await solve_open_puzzle(server, kiosk, sid, gap_s=2.0)
            await expect(tablet.locator("#watch-feed")).to_contain_text("Solved puzzle 1")
            for _ in range(3):
                await server.advance(25.0)
            await expect(tablet.locator("#watch-feed")).to_contain_text("In difficulty")
            # The person's current probabilities per category (issue 25), from the policy.
            await expect(tablet.locator("#watch-odds")).to_contain_text("information 25 %")
            await expect(tablet.locator("#watch-odds")).to_contain_text("emotional 25 %")
            SHOTS.mkdir(exist_ok=True)
            await tablet.screenshot(path=SHOTS / "teach-watch-nonogram-1280x800.png")
            await tablet.click("#watch-stop")  # a stop asks for a second tap (issue 33, item 6)
            await expect(tablet.locator("#watch-stop")).to_have_text(
                "Tap again: stop Robin's puzzles"
            )
            await tablet.click("#watch-stop")
            await expect(tablet.locator("#watch-now")).to_have_text(
                "ended: stopped by the instructor"
            )
        await browser.close()
