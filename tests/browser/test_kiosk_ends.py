"""Issue 33, item 14: the puzzle kiosk holds "Solved in N seconds!" long enough to read, and
says the instructor stopped the puzzles rather than "All puzzles done" at puzzle 1."""

from __future__ import annotations

import pytest
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from tests.browser.axe import SIZES, at_every_size
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.browser.test_nonogram_page import SMALL, tap_solution
from tests.browser.test_pages import local_only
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
