"""The nonogram kiosk in Chromium: a whole protocol played by tapping cells, the robot helping."""

from __future__ import annotations

import asyncio

import pytest
from playwright.async_api import Page, async_playwright, expect

from app.auth.models import Role
from app.scenarios.nonogram.puzzles import FILLED
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.browser.test_pages import local_only
from tests.sessions.live import Server, running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser

SMALL = {"pre_level": "easy", "interaction": ["medium", "easy"], "post_level": "easy"}


async def tap_solution(page: Page, server: Server, session_id: int, *, gap_s: float) -> None:
    tutor = server.app.state.tutors.live[session_id].tutor
    index, puzzle = tutor.index, tutor.puzzle
    for r, row in enumerate(puzzle.solution):
        for c, black in enumerate(row):
            if black and tutor.index == index and tutor.board[r][c] != FILLED:
                await server.advance(gap_s)
                before = len(tutor.solved)
                await page.click(f"#cell-{r}-{c}")
                # wait until the server has the move: the tap is a websocket round trip
                for _ in range(200):
                    if len(tutor.solved) > before or tutor.done or tutor.board[r][c] == FILLED:
                        break
                    await asyncio.sleep(0.01)


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_solving_the_puzzles_on_the_kiosk(database_url: str) -> None:
    async with (
        running_server(database_url, virtual_robot=True, nonogram=SMALL) as server,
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
        await kiosk.goto(f"{server.url}/nonogram")
        await kiosk.click("#people button >> text=R.")
        await kiosk.click("#go")  # the start is confirmed (issue 23, item 14)
        await expect(kiosk.locator("#where")).to_contain_text("Puzzle 1 of 4")
        await expect(kiosk.locator("#where")).to_contain_text("On your own")
        sid = next(iter(server.app.state.tutors.live))
        tutor = server.app.state.tutors.live[sid].tutor

        # A wrong cell, marked and undone; then an empty mark with the other tool.
        puzzle = tutor.puzzle
        r, c = next((r, c) for r in range(5) for c in range(5) if not puzzle.solution[r][c])
        await kiosk.click(f"#cell-{r}-{c}")
        await expect(kiosk.locator(f"#cell-{r}-{c}")).to_have_class("cell filled")
        await kiosk.click("#undo")
        await expect(kiosk.locator(f"#cell-{r}-{c}")).to_have_class("cell")
        await kiosk.click("#tool-empty")
        await kiosk.click(f"#cell-{r}-{c}")
        await expect(kiosk.locator(f"#cell-{r}-{c}")).to_have_class("cell empty")
        await kiosk.click("#tool-fill")
        await kiosk.screenshot(path=SHOTS / "nonogram-pre-1280x800.png")
        await tap_solution(kiosk, server, sid, gap_s=2.0)

        # With the robot: the 8x8 puzzle; a long pause brings a supportive behaviour.
        await expect(kiosk.locator("#where")).to_contain_text("With the robot")
        await expect(kiosk.locator("#cell-7-7")).to_be_visible()
        for _ in range(6):
            await server.advance(11.0)
            if tutor.given:
                break
        await expect(kiosk.locator("#subtitle")).not_to_contain_text("Solved")
        said = await kiosk.locator("#subtitle").text_content()
        assert said and said.strip()
        await expect(robot.locator("#line")).to_have_text(said)
        await kiosk.screenshot(path=SHOTS / "nonogram-support-1280x800.png")
        while not tutor.done:
            await tap_solution(kiosk, server, sid, gap_s=1.0)
        await expect(kiosk.locator("#finished")).to_be_visible()
        await kiosk.screenshot(path=SHOTS / "nonogram-finished-1280x800.png")
        await browser.close()
        assert outside == []
