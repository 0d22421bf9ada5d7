"""The virtual robot page in Debian's Chromium: it says what the session says, in its colours."""

from __future__ import annotations

import pytest
from playwright.async_api import async_playwright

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
        await page.wait_for_function(
            "document.getElementById('status').textContent === 'all sessions'"
        )
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=sid)
            await server.advance(8)  # the warm-up walk times out and runs
            said = (await tablet.wait(lambda: tablet.of("subtitle")))[0]["text"]
            await page.wait_for_function(
                "text => document.getElementById('line').textContent === text", arg=said
            )
            await tablet.call(
                "action.initiate", session_id=sid, action_type="time", style="positive"
            )
            green = "getComputedStyle(document.documentElement).getPropertyValue('--eye').trim()"
            await page.wait_for_function(f"{green} === '#38d96b'")
            await tablet.call(
                "action.initiate", session_id=sid, action_type="get_closer", style="neutral"
            )
            await page.wait_for_function(
                "document.getElementById('head').classList.contains('forward')"
            )
        SHOTS.mkdir(exist_ok=True)
        await page.screenshot(path=SHOTS / "robot-1280x800.png")
        await browser.close()
        assert outside == []  # nothing loaded from outside the server
