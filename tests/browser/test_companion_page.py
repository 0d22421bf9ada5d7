"""The companion's kiosk in Chromium: the menu, photos, a song, stopping, rating, the end."""

from __future__ import annotations

import pytest
from playwright.async_api import TimeoutError as PlaywrightTimeout
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from tests.browser.axe import at_every_size
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.browser.test_pages import local_only
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser

# Every turn the user's; activities a tenth of their length; a 4-minute session.
SHORT = {"session_s": 240.0, "time_scale": 0.1, "user_picks": 1.0}
# How many rows the rating's buttons take.
ROWS = "new Set([...document.querySelectorAll('#stars button')].map((b) => b.offsetTop)).size"


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_a_session_on_the_kiosk(database_url: str) -> None:
    async with (
        running_server(database_url, virtual_robot=True, companion=SHORT) as server,
        async_playwright() as playwright,
    ):
        token = await server.token(Role.INSTRUCTOR)
        await make_participant(server, token)
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        kiosk = await browser.new_page(viewport={"width": 1280, "height": 800})
        robot = await browser.new_page(viewport={"width": 1280, "height": 800})
        outside: list[str] = []
        for page in (kiosk, robot):
            local_only(page, server.url, outside)
        SHOTS.mkdir(exist_ok=True)
        await robot.goto(f"{server.url}/robot")
        await kiosk.goto(f"{server.url}/companion?condition=explicit")
        await kiosk.click("#people button >> text=R.")
        await kiosk.click("#go")  # the start is confirmed (issue 23, item 14)

        # The menu, by category; choose photos of animals: eight generated photos.
        await expect(kiosk.locator("#choose")).to_be_visible()
        await expect(kiosk.locator("#menu h2")).to_have_text(["photos", "videos", "music"])
        await kiosk.screenshot(path=SHOTS / "companion-menu-1280x800.png")
        await kiosk.click('[data-activity="animals"]')
        await expect(kiosk.locator("#what")).to_have_text("Photos of animals")
        await expect(kiosk.locator("#subtitle")).to_have_text("Good choice: photos of animals.")
        await expect(robot.locator("#line")).to_have_text("Good choice: photos of animals.")
        await server.advance(1.0)
        await expect(kiosk.locator("#stage svg")).to_be_visible()
        await kiosk.screenshot(path=SHOTS / "companion-photo-1280x800.png")
        assert await at_every_size(kiosk, "companion-photo") == {}  # axe and cut-off words too
        await server.advance(4.0)  # 8 photos x 5 s x 0.1

        # C1: asked after every activity; rate it 4.
        await expect(kiosk.locator("#rating")).to_be_visible()
        await expect(kiosk.locator("#rating-text")).to_have_text(
            "How much did you like looking at photos of animals?"
        )
        # The six answers in one row at every size: the five stars wrapped onto a row of their
        # own (issue 33, item 15).
        for width, height in ((1280, 800), (1024, 600), (390, 844)):
            await kiosk.set_viewport_size({"width": width, "height": height})
            rows = await kiosk.evaluate(ROWS)
            assert rows == 1, (width, rows)
        assert await at_every_size(kiosk, "companion-rating") == {}
        await kiosk.click('[data-rating="4"]')
        await expect(kiosk.locator("#rating")).to_be_hidden()

        # A song, stopped part way and confirmed.
        await expect(kiosk.locator("#choose")).to_be_visible()
        await kiosk.click('[data-activity="noise"]')
        await server.advance(2.0)
        await expect(kiosk.locator("#stage canvas")).to_be_visible()
        await kiosk.screenshot(path=SHOTS / "companion-music-1280x800.png")
        await kiosk.click("#stop")
        await expect(kiosk.locator("#confirm-text")).to_have_text("Stop listening to some noise?")
        await expect(kiosk.locator("#subtitle")).to_have_text("Stop listening to some noise?")
        # Answered, the question leaves the subtitle too (it stayed, issue 33, item 15).
        await kiosk.click("#confirm-no")
        await expect(kiosk.locator("#confirm")).to_be_hidden()
        await expect(kiosk.locator("#subtitle")).to_have_text("")
        await kiosk.click("#stop")
        await kiosk.click("#confirm-yes")
        await expect(kiosk.locator("#rating")).to_be_visible()
        await kiosk.click('[data-rating="0"]')

        # Run out the session: every menu gets cooking, every rating 3.
        for _ in range(400):
            if await kiosk.locator("#done").is_visible():
                break
            try:  # what shows can change between looking and tapping: then look again
                if await kiosk.locator("#rating").is_visible():
                    await kiosk.click('[data-rating="3"]', timeout=1000)
                elif await kiosk.locator("#choose").is_visible():
                    await kiosk.click('[data-activity="cooking"]', timeout=1000)
            except PlaywrightTimeout:
                continue
            await server.advance(2.0)
        await expect(kiosk.locator("#done")).to_be_visible()
        # Nothing the robot said before is left under the end screen (issue 33, item 15).
        await expect(kiosk.locator("#subtitle")).to_be_hidden()
        assert await at_every_size(kiosk, "companion-done") == {}
        await browser.close()
        assert outside == []
