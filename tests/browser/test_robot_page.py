"""The virtual robot page in Debian's Chromium: it says what the session says, in its colours."""

from __future__ import annotations

import asyncio
import re

import pytest
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from tests.browser.axe import at_every_size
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
        await expect(page.locator("#status")).to_have_text("all sessions: none live, idle")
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


EYE = "getComputedStyle(document.documentElement).getPropertyValue('--eye').trim()"


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_robot_page_picks_one_session_and_goes_idle_when_it_ends(database_url: str):
    """Issue 33, item 10: two live sessions; the page offers them in a picker, acts out only the
    one picked, and after Stop shows that the session ended instead of its last line."""
    async with (
        running_server(database_url, virtual_robot=True) as server,
        async_playwright() as playwright,
    ):
        token = await server.token(Role.INSTRUCTOR)
        robin = await make_participant(server, token)
        sam = await make_participant(server, token, code="T02", display_name="Sam", icon="owl")
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = await browser.new_page(viewport={"width": 1280, "height": 800})
        async with server.client(token=token) as tablet:
            first = (await tablet.call("session.start", participant_id=robin))["session_id"]
            second = (await tablet.call("session.start", participant_id=sam))["session_id"]
            await page.goto(f"{server.url}/robot")
            picker = page.get_by_label("Act out")
            await expect(picker.locator("option")).to_have_text(
                [
                    "All sessions",
                    f"Robin · coach (session {first})",
                    f"Sam · coach (session {second})",
                ]
            )
            await picker.select_option(str(first))
            await expect(page).to_have_url(f"{server.url}/robot?session={first}")
            await expect(page.locator("#status")).to_have_text(
                f"acting out Robin · coach (session {first})"
            )
            await server.advance(1)
            await tablet.call(
                "action.initiate", session_id=second, action_type="time", style="positive"
            )
            await tablet.call(
                "action.initiate", session_id=first, action_type="reward", style="positive"
            )
            await expect(page.locator("#line")).not_to_have_text("")
            said = await page.locator("#line").text_content()
            assert said and "Sam" not in said and "of this" not in said  # Robin's praise only
            assert await page.evaluate(EYE) == "#38d96b"
            await server.advance(1)
            await expect(page.locator("#line")).to_have_text(said)  # Sam's time line never came

            await tablet.call("session.stop", session_id=first)
            await expect(page.locator("#line")).to_have_text("The session has ended.")
            await expect(page.locator("#status")).to_have_text(
                f"session {first}: not running, idle", timeout=8000
            )
            assert await page.evaluate(EYE) == "#5b6478"
            SHOTS.mkdir(exist_ok=True)
            assert await at_every_size(page, "robot-ended") == {}
            await page.get_by_label("Act out").select_option("")
            await expect(page.locator("#status")).to_have_text("all sessions (1 live)")
            assert await at_every_size(page, "robot-picker") == {}
        await browser.close()
