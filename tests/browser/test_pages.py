"""The tablet, the kiosk and the robot page together in Chromium, on the simulated clock."""

from __future__ import annotations

import pytest
from playwright.async_api import Browser, Page, Playwright, async_playwright, expect

from app.auth.models import Role
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.conftest import STAFF
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser


def local_only(page: Page, base: str, outside: list[str]) -> None:
    host = base.split("//")[1]
    page.on("request", lambda r: None if host in r.url.split("/")[2] else outside.append(r.url))


async def landscape_tablet(
    playwright: Playwright, base: str, outside: list[str]
) -> tuple[Browser, Page]:
    """Chromium and its page at a landscape tablet's size (1280x800), which may reach only
    `base` (what it asked of anyone else goes in `outside`); the screenshots' folder made."""
    browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
    page = await browser.new_page(viewport={"width": 1280, "height": 800})
    local_only(page, base, outside)
    SHOTS.mkdir(exist_ok=True)
    return browser, page


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_teaching_a_session_from_the_tablet_and_the_kiosk(database_url: str):
    async with (
        # Algorithm 3 offers the instructor's exemplar straight back, which this walk-through
        # answers; the tree learner waits for more than one moment and a few quiet ticks.
        running_server(database_url, virtual_robot=True, session={"classifier": "knn"}) as server,
        async_playwright() as playwright,
    ):
        token = await server.token(Role.INSTRUCTOR)
        await make_participant(server, token)
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        outside: list[str] = []
        tablet = await browser.new_page(viewport={"width": 1280, "height": 800})
        kiosk = await browser.new_page(viewport={"width": 1024, "height": 600})  # a kiosk screen
        robot = await browser.new_page(viewport={"width": 1280, "height": 800})
        for page in (tablet, kiosk, robot):
            local_only(page, server.url, outside)
        SHOTS.mkdir(exist_ok=True)

        # Sign in on the tablet.
        await tablet.goto(f"{server.url}/teach")
        email, password = STAFF[Role.INSTRUCTOR]
        await tablet.fill("#email", email)
        await tablet.fill("#password", password)
        await tablet.click("#login button")
        await expect(tablet.locator("#empty")).to_be_visible()
        await tablet.screenshot(path=SHOTS / "teach-empty-1280x800.png")

        # Start a session from the kiosk.
        await robot.goto(f"{server.url}/robot")
        await kiosk.goto(f"{server.url}/kiosk")
        await kiosk.click("#people button >> text=R.")
        await expect(kiosk.locator("#start-text")).to_have_text("Start week 1, run 1, Robin?")
        await kiosk.screenshot(path=SHOTS / "kiosk-confirm-1024x600.png")
        await kiosk.click("#go")
        await expect(kiosk.locator("#subtitle")).to_contain_text("Week 1, run 1")

        # The warm-up walk comes to the tablet for its style, with a countdown; accept it.
        await server.advance(1)
        await expect(tablet.locator("#who")).to_have_text("Robin")
        await expect(tablet.locator("#card-what")).to_have_text("walk · neutral")
        await expect(tablet.locator("#card-left")).to_have_text("6 s")
        said = (await tablet.locator("#card-say").text_content()).strip("“”")
        await tablet.screenshot(path=SHOTS / "teach-suggestion-1280x800.png")
        await tablet.click("#accept")
        await expect(kiosk.locator("#subtitle")).to_have_text(said)
        await expect(robot.locator("#line")).to_have_text(said)
        await expect(tablet.locator("#history div").first).to_have_text("accepted · walk (neutral)")

        # Initiate from the grid; pairings Table II lacks are disabled.
        await expect(tablet.locator('[data-action="social/neutral"]')).to_be_disabled()
        await server.advance(20)
        await tablet.click('[data-action="time/positive"]')
        await expect(tablet.locator("#history div").first).to_have_text(
            "initiated · time (positive)"
        )

        # The learner suggests the same in a similar state: refuse it.
        for _ in range(60):
            await server.advance(1)
            if await tablet.locator("#card-body").is_visible():
                break
        await expect(tablet.locator("#card-what")).to_have_text("time · positive")
        await tablet.click("#refuse")
        await expect(tablet.locator("#history div").first).to_have_text("refused · time (positive)")

        # Another exemplar; let what it leads to time out.
        await tablet.click('[data-action="reward/positive"]')
        for _ in range(60):
            await server.advance(1)
            if await tablet.locator("#card-body").is_visible():
                break
        await server.advance(7)
        await expect(tablet.locator("#history div").first).to_contain_text("let pass")

        # A PRE check: the kiosk asks, the participant answers, the tablet shows it.
        await tablet.click('[data-action="check_user/sympathetic"]')
        await expect(kiosk.locator("#pre")).to_be_visible()
        await kiosk.screenshot(path=SHOTS / "kiosk-pre-1024x600.png")
        await kiosk.click('#pre [data-answer="good"]')
        await server.advance(1)
        await expect(tablet.locator("#pre")).to_have_text("good")
        # Readiness beside the learner figures: the refusal and the timeout so far.
        await expect(tablet.locator("#readiness")).to_contain_text(
            "accepted, of its last 2 suggestions you answered or let pass"
        )
        await expect(tablet.locator("#readiness")).to_contain_text("25 %")
        await expect(tablet.locator("[data-readiness]")).to_have_text(
            "teach more: too few answers yet"
        )
        await tablet.screenshot(path=SHOTS / "teach-live-1280x800.png")

        # Supervised to autonomous, with a confirmation.
        await tablet.click("#switch")
        await expect(tablet.locator("#switch")).to_have_text("Tap again: run on its own")
        await tablet.click("#switch")
        await server.advance(1)
        await expect(tablet.locator("#mode-now")).to_have_text("autonomous")
        await kiosk.screenshot(path=SHOTS / "kiosk-run-1024x600.png")
        await robot.screenshot(path=SHOTS / "robot-session-1280x800.png")
        await browser.close()
        assert outside == []  # no page loads anything from outside the server


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_several_sessions_side_by_side(database_url: str):
    async with running_server(database_url) as server, async_playwright() as playwright:
        token = await server.token(Role.INSTRUCTOR)
        first = await make_participant(server, token)
        second = await make_participant(server, token, code="T02", display_name="Kim")
        async with server.client(token=token) as control:
            await control.call("session.start", participant_id=first)
            await control.call("session.start", participant_id=second, week=5, run=3)
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        tablet = await browser.new_page(viewport={"width": 1280, "height": 800})
        await tablet.goto(f"{server.url}/teach")
        email, password = STAFF[Role.INSTRUCTOR]
        await tablet.fill("#email", email)
        await tablet.fill("#password", password)
        await tablet.click("#login button")
        await server.advance(2)
        await tablet.click("#overview-toggle")
        cards = tablet.locator("#overview button")
        await expect(cards).to_have_count(2)
        await expect(tablet.locator("#overview")).to_contain_text("Robin")
        await expect(tablet.locator("#overview")).to_contain_text("week 5, run 3")
        await expect(cards.first).to_have_class("waiting")  # the warm-up walk awaits its style
        SHOTS.mkdir(exist_ok=True)
        await tablet.screenshot(path=SHOTS / "teach-overview-1280x800.png")
        await tablet.click("#overview button >> text=Kim")
        await expect(tablet.locator("#who")).to_have_text("Kim")
        await browser.close()
