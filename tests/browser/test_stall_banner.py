"""Issue 22: the tablet says when a session has stalled, and stops saying it once it ticks."""

from __future__ import annotations

import pytest
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from app.sessions import watchdog
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.conftest import STAFF
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_a_stalled_session_is_said_on_the_tablet(database_url: str) -> None:
    async with running_server(database_url) as server, async_playwright() as playwright:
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
            sid = (await kiosk.call("session.start", participant_id=pid))["session_id"]
            await expect(tablet.locator("#tabs button")).to_have_count(1, timeout=8000)
            await server.advance(2)
            await expect(tablet.locator("#hr")).not_to_have_text("–")
            banner = tablet.locator("#stalled")
            await expect(banner).to_be_hidden()

            runner = server.app.state.engine.live[sid]
            healthy = runner.commit

            async def stuck(batch):
                runner.commit = healthy
                await server.clock.sleep(10**6)

            runner.commit = stuck
            await server.advance(watchdog.STALL_S + 1)
            await expect(banner).to_be_visible()
            await expect(banner).to_contain_text("This session has stalled")
            SHOTS.mkdir(exist_ok=True)
            await tablet.screenshot(path=SHOTS / "teach-stalled-1280x800.png")

            await server.advance(watchdog.RESTART_AFTER_S)
            for _ in range(20):  # restarted: states flow again and the banner goes
                await server.advance(0.5)
                if not await banner.is_visible():
                    break
            await expect(banner).to_be_hidden()
        await browser.close()
