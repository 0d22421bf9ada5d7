"""Issue 33, items 14 and 16: the puzzle kiosk holds "Solved in N seconds!" long enough to
read, and says the instructor stopped the puzzles rather than "All puzzles done" at puzzle 1; a
kiosk's call for help is on the tablet at once."""

from __future__ import annotations

import pytest
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from tests.browser.axe import SIZES, at_every_size
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.browser.test_nonogram_page import SMALL, tap_solution
from tests.browser.test_pages import local_only
from tests.browser.test_teach_screens import sign_in
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_puzzle_kiosk_holds_the_solved_line_and_says_it_was_stopped(
    database_url: str,
) -> None:
    async with (
        running_server(database_url, nonogram=SMALL) as server,
        async_playwright() as playwright,
    ):
        token = await server.token(Role.INSTRUCTOR)
        await make_participant(server, token)
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        kiosk = await browser.new_page(viewport={"width": 1280, "height": 800})
        outside: list[str] = []
        local_only(kiosk, server.url, outside)
        SHOTS.mkdir(exist_ok=True)
        await kiosk.goto(f"{server.url}/nonogram")
        await kiosk.click("#people button >> text=R.")
        await kiosk.click("#go")
        await expect(kiosk.locator("#where")).to_contain_text("Puzzle 1 of 4")
        sid = next(iter(server.app.state.tutors.live))
        await tap_solution(kiosk, server, sid, gap_s=2.0)

        # The next puzzle is on the board, and its words wait while "Solved" is read.
        await expect(kiosk.locator("#where")).to_contain_text("Puzzle 2 of 4")
        await expect(kiosk.locator("#subtitle")).to_contain_text("Solved in")
        for name, (width, height) in SIZES.items():  # within the hold: screenshots only
            await kiosk.set_viewport_size({"width": width, "height": height})
            await kiosk.screenshot(path=SHOTS / f"nonogram-solved-{name}.png")
        await kiosk.set_viewport_size({"width": 1280, "height": 800})
        await expect(kiosk.locator("#subtitle")).to_contain_text("Solved in", timeout=10)
        await expect(kiosk.locator("#subtitle")).to_have_text(
            "Now we solve puzzles together. I am watching.", timeout=6000
        )

        # The instructor stops at puzzle 2 of 4: the kiosk says so.
        async with server.client(token=token) as tablet:
            await tablet.call("nonogram.stop", session_id=sid)
        await expect(kiosk.locator("#finished")).to_be_visible()
        await expect(kiosk.locator("#finished")).to_contain_text(
            "The instructor stopped the puzzles."
        )
        await expect(kiosk.locator("#finished")).not_to_contain_text("All puzzles done")
        assert await at_every_size(kiosk, "nonogram-stopped") == {}
        await browser.close()
        assert outside == []


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_a_kiosk_call_for_help_is_on_the_tablet_at_once(database_url: str) -> None:
    """Issue 33, item 16: two live sessions, the tablet showing Sam's; Robin taps "Help / stop"
    on the kiosk, then "I need to stop": the tablet says so across its top at once, at every
    size, and "Show" opens Robin's session."""
    async with running_server(database_url) as server, async_playwright() as playwright:
        token = await server.token(Role.INSTRUCTOR)
        await make_participant(server, token)
        sam = await make_participant(server, token, code="T02", display_name="Sam")
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        tablet = await browser.new_page(viewport={"width": 1280, "height": 800})
        kiosk = await browser.new_page(viewport={"width": 1024, "height": 600})
        outside: list[str] = []
        for page in (tablet, kiosk):
            local_only(page, server.url, outside)
        SHOTS.mkdir(exist_ok=True)
        await kiosk.goto(f"{server.url}/kiosk")
        await expect(kiosk.locator("#help-open")).to_be_hidden()  # no session: no one to call
        await kiosk.click("#people button >> text=R.")
        await kiosk.click("#go")
        await expect(kiosk.locator("#help-open")).to_be_visible()
        async with server.client(token=token) as staff:
            other = (await staff.call("session.start", participant_id=sam))["session_id"]
        await sign_in(tablet, server.url)
        tab = tablet.locator("#tabs button", has_text="Sam")
        await tab.click()
        await expect(tablet.locator("#who")).to_have_text("Sam")
        await server.advance(1)

        await kiosk.click("#help-open")
        await expect(kiosk.get_by_role("dialog")).to_be_visible()
        assert await at_every_size(kiosk, "kiosk-help-choices") == {}
        await kiosk.get_by_role("button", name="I need to stop").click()
        await expect(kiosk.locator("#help-said")).to_contain_text("The instructor knows")
        assert await at_every_size(kiosk, "kiosk-help-told") == {}

        call = tablet.locator("#help-calls .call")
        await expect(call).to_have_count(1, timeout=2000)  # at once: no poll, the event itself
        await expect(call.locator("strong")).to_have_text("Robin needs to stop")
        # In view at every size, above the panel (the panel's own checks are the tablet's tests).
        for name, (width, height) in SIZES.items():
            await tablet.set_viewport_size({"width": width, "height": height})
            box = await call.bounding_box()
            assert box and box["y"] >= 0 and box["y"] + box["height"] <= height, name
            await tablet.screenshot(path=SHOTS / f"teach-help-call-{name}.png")
        await tablet.set_viewport_size({"width": 1280, "height": 800})
        await expect(tablet.locator("#who")).to_have_text("Sam")  # it did not change the page
        await call.get_by_role("button", name="Show").click()
        await expect(tablet.locator("#who")).to_have_text("Robin")
        await call.get_by_role("button", name="Seen").click()
        await expect(tablet.locator("#help-calls")).to_be_hidden()
        # A reload replays the log; a call marked seen stays seen.
        await tablet.reload()
        await expect(tablet.locator("#tabs button")).to_have_count(2)
        await expect(tablet.locator("#help-calls")).to_be_hidden()
        assert other
        await browser.close()
        assert outside == []
