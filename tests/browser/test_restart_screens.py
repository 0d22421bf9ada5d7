"""Issue 23, items 8 and 12, across a real restart: a real `insitu serve` process runs Jo's
session from the kiosk, dies with SIGKILL (no shutdown, so nobody is told), and a new process
comes up on the same port. The restart closes the interrupted session (tests/test_crash.py); the
tablet, reconnecting by itself, must show it ended with its grid off, and the kiosk must offer the
way back to the start, not stay on the run."""

from __future__ import annotations

import asyncio
import re
import signal
import subprocess
from urllib.parse import urlparse

import httpx
import pytest
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from app.bench import process
from tests.browser.axe import at_every_size
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.browser.test_pages import local_only
from tests.browser.test_teach_screens import sign_in
from tests.conftest import STAFF, TEST_SECRET
from tests.test_participants import participant

pytestmark = pytest.mark.browser


def start(database_url: str, port: int | None = None) -> tuple[subprocess.Popen[bytes], str]:
    env = {
        "APP_DATABASE_URL": database_url,
        "APP_ENVIRONMENT": "development",  # an open kiosk: no pairing needed here
        "APP_AUTH__SECRET_KEY": TEST_SECRET,  # the same on both: the tablet's token survives
    }
    return process.serve(env, port=port)


async def enrol(base: str) -> int:
    email, password = STAFF[Role.INSTRUCTOR]
    async with httpx.AsyncClient(base_url=base) as http:
        login = await http.post("/api/auth/login", data={"username": email, "password": password})
        token = login.json()["access_token"]
        made = await http.post(
            "/api/participants",
            json=participant(code="R01", display_name="Jo", icon="otter"),
            headers={"Authorization": f"Bearer {token}"},
        )
    assert made.status_code == 201, made.text
    return int(made.json()["id"])


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_screens_after_a_server_restart(database_url: str) -> None:
    server, base = await asyncio.to_thread(start, database_url)
    try:
        jo = await enrol(base)
        async with async_playwright() as playwright:
            browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            tablet = await browser.new_page(viewport={"width": 1280, "height": 800})
            kiosk = await browser.new_page(viewport={"width": 1024, "height": 600})
            outside: list[str] = []
            for page in (tablet, kiosk):
                local_only(page, base, outside)
            SHOTS.mkdir(exist_ok=True)
            await sign_in(tablet, base)
            await expect(tablet.locator("#empty")).to_be_visible()

            # Jo starts her run at the kiosk; the tablet shows it, its grid ready to teach.
            await kiosk.goto(f"{base}/kiosk")
            await kiosk.click(f'#people [data-participant="{jo}"]')
            await kiosk.click("#go")
            await expect(kiosk.locator("#subtitle")).to_contain_text("Week 1, run 1")
            await expect(tablet.locator("#who")).to_have_text("Jo")
            time_left = tablet.locator('[data-action="time/positive"]')
            await expect(time_left).to_be_enabled()
            await expect(tablet.locator("#mode-now")).to_have_text("supervised")

            # The server dies mid-run and another comes up where it was.
            server.send_signal(signal.SIGKILL)
            await asyncio.to_thread(server.wait, 10)
            await expect(tablet.locator("#offline")).to_be_visible()
            port = urlparse(base).port
            server, base = await asyncio.to_thread(start, database_url, port)

            # The tablet reconnects by itself and learns the session is over: nothing to
            # initiate on it, and the card says so (item 8).
            await expect(tablet.locator("#offline")).to_be_hidden(timeout=15000)
            await expect(tablet.locator("#grid-note")).to_have_text(
                "The session has ended: nothing to initiate.", timeout=10000
            )
            await expect(tablet.locator("#grid")).to_be_hidden()
            assert await time_left.is_disabled()
            await expect(tablet.locator("#mode-now")).to_have_text(
                "ended: the server stopped while the session ran"
            )
            await expect(tablet.locator("#card-empty")).to_have_text(
                "Jo's session has ended. The server stopped while it ran. "
                "Close it when you are done with it."
            )
            # and the live panel does not go on showing the last figures as if live
            await expect(tablet.locator("#segment")).to_have_text("ended")
            await expect(tablet.locator("#segment-note")).to_have_text(
                re.compile(r"^ended 0:\d\d into 30:00$")
            )
            await expect(tablet.locator("#stalled")).to_be_hidden()  # ended, not stalled
            for figure in ("segment-left", "hr", "speed", "pre", "robot", "sensors", "style"):
                await expect(tablet.locator(f"#{figure}")).to_have_text("–")
            assert await at_every_size(tablet, "teach-after-restart") == {}

            # The kiosk is not left on the run: it says so, with the way back (item 12).
            await expect(kiosk.locator("#home")).to_be_visible(timeout=10000)
            await expect(kiosk.locator("#subtitle")).to_have_text(
                "Sorry, Jo: the run stopped because the system had to restart."
                " The instructor can start it again."
            )
            await expect(kiosk.locator("#now")).to_be_hidden()  # no part's clock left running
            await expect(kiosk.locator("#pre")).to_be_hidden()
            assert await at_every_size(kiosk, "kiosk-after-restart") == {}
            await kiosk.click("#home")
            await expect(kiosk.locator(f'#people [data-participant="{jo}"]')).to_be_enabled()
            await browser.close()
            assert outside == []
    finally:
        server.send_signal(signal.SIGINT)
        await asyncio.to_thread(server.wait, 30)
