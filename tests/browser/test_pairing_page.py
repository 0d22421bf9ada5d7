"""Pairing a kiosk screen in Chromium: refused unpaired, a code typed once, then the people."""

from __future__ import annotations

import re

import pytest
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.conftest import STAFF
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_pairing_a_kiosk(database_url: str) -> None:
    closed = {"auth": {"secret_key": "k" * 48, "open_kiosk": False}}
    async with running_server(database_url, **closed) as server, async_playwright() as playwright:
        token = await server.token(Role.INSTRUCTOR)
        await make_participant(server, token)
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        kiosk = await browser.new_page(viewport={"width": 1024, "height": 600})
        await kiosk.goto(f"{server.url}/kiosk")
        await expect(kiosk.locator("#pairing")).to_be_visible()
        SHOTS.mkdir(exist_ok=True)
        await kiosk.screenshot(path=SHOTS / "kiosk-pairing-1024x600.png")
        await kiosk.fill("#pairing-code", "000000")
        await kiosk.click("#pairing button")
        await expect(kiosk.locator("#pairing-error")).to_have_text(
            "That code is unknown or has expired."
        )
        # The instructor makes a code on the tablet.
        tablet = await browser.new_page(viewport={"width": 1280, "height": 800})
        await tablet.goto(f"{server.url}/teach")
        email, password = STAFF[Role.INSTRUCTOR]
        await tablet.fill("#email", email)
        await tablet.fill("#password", password)
        await tablet.click("#login button")
        await tablet.click("#pair")
        await expect(tablet.locator("#pair-digits")).to_have_text(re.compile(r"^\d{6}$"))
        await tablet.screenshot(path=SHOTS / "teach-pairing-1280x800.png")
        code = await tablet.locator("#pair-digits").text_content()
        assert code is not None
        await kiosk.fill("#pairing-code", code)
        await kiosk.click("#pairing button")
        await expect(kiosk.locator("#people button >> text=R.")).to_be_visible()
        await expect(kiosk.locator("#pairing")).to_have_count(0)
        await browser.close()
