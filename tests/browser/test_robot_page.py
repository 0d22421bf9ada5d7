"""The virtual robot page in Debian's Chromium: it says what the session says, in its colours."""

from __future__ import annotations

import asyncio
import re

import pytest
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_robot_page_acts_out_a_session(database_url: str):
    async with (
        running_server(database_url, virtual_robot=True) as server,
        async_playwright() as playwright,
    ):
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = await browser.new_page(viewport={"width": 1280, "height": 800})
        outside: list[str] = []
        page.on(
            "request",
            lambda r: (
                None
                if r.url.startswith(server.url.replace("http", ""))
                or r.url.startswith(server.url)
                or r.url.startswith("ws://127.0.0.1")
                else outside.append(r.url)
            ),
        )
        await page.goto(f"{server.url}/robot")
        # `expect`, not `wait_for_function`: its string predicates are eval'd in the page,
        # which the page's Content-Security-Policy forbids (no 'unsafe-eval')
        await expect(page.locator("#status")).to_have_text("all sessions")
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=sid)
            await server.advance(8)  # the warm-up walk times out and runs
            said = (await tablet.wait(lambda: tablet.of("subtitle")))[0]["text"]
            await expect(page.locator("#line")).to_have_text(said)
            await tablet.call(
                "action.initiate", session_id=sid, action_type="time", style="positive"
            )
            green = "getComputedStyle(document.documentElement).getPropertyValue('--eye').trim()"
            for _ in range(100):  # page.evaluate runs over CDP, outside the page's CSP
                if await page.evaluate(green) == "#38d96b":
                    break
                await asyncio.sleep(0.05)
            assert await page.evaluate(green) == "#38d96b"
            await tablet.call(
                "action.initiate", session_id=sid, action_type="get_closer", style="neutral"
            )
            await expect(page.locator("#head")).to_have_class(re.compile(r"\bforward\b"))
        SHOTS.mkdir(exist_ok=True)
        await page.screenshot(path=SHOTS / "robot-1280x800.png")
        await browser.close()
        assert outside == []  # nothing loaded from outside the server
