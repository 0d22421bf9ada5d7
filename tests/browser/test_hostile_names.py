"""Names that are markup, on every page that shows names: shown as text, never run (issue 17).

An instructor who named a participant `<img src=x onerror=...>` once ran script on the admin's
tablet through `innerHTML`. Here such names go through the kiosk's picker and confirmation, the
tablet's tabs, its "All sessions" overview, a live session and the watch view of a nonogram
session, the nonogram and companion kiosks, the robot page and every tab of the research page.
Each page also records Content-Security-Policy violations and console errors: a page that needed
an inline script or style to work would show up here even with no hostile name on it.
"""

from __future__ import annotations

import pytest
from playwright.async_api import BrowserContext, ConsoleMessage, Page, async_playwright, expect

from app.auth.models import Role
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.browser.test_pages import local_only
from tests.conftest import STAFF
from tests.nonogram.test_tutor_protocol import SMALL
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser

IMG = '<img src=x onerror="window.__xss=1">'
SVG = '"><svg onload=window.__xss=1>'
SCRIPT = "<script>window.__xss=1</script>"
WATCH = """
window.__violations = [];
document.addEventListener("securitypolicyviolation",
  (e) => window.__violations.push(`${e.violatedDirective} ${e.blockedURI} ${e.lineNumber}`));
"""


def _error(message: ConsoleMessage) -> bool:
    # Chromium's own /favicon.ico request (the pages have none) is a 404 no page event shows;
    # a resource a page asks for, such as an injected <img src=x>, is caught by its response.
    favicon = "Failed to load resource" in message.text and "404" in message.text
    return message.type == "error" and not favicon


async def open_page(
    context: BrowserContext, url: str, errors: list[str], outside: list[str]
) -> Page:
    page = await context.new_page()
    page.on("console", lambda m: errors.append(f"{url}: {m.text}") if _error(m) else None)
    page.on("pageerror", lambda e: errors.append(f"{url}: {e}"))
    page.on("response", lambda r: errors.append(f"{r.status} {r.url}") if r.status >= 400 else None)
    local_only(page, url.rsplit("/", 1)[0], outside)
    await page.goto(url)
    return page


async def sign_in(page: Page, role: Role) -> None:
    email, password = STAFF[role]
    await page.fill("#email", email)
    await page.fill("#password", password)
    await page.click("#login button")


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_hostile_names_are_shown_as_text_and_never_run(database_url: str) -> None:
    async with (
        running_server(database_url, virtual_robot=True, nonogram=SMALL) as server,
        async_playwright() as playwright,
    ):
        token = await server.token(Role.INSTRUCTOR)
        img = await make_participant(server, token, code="H01", display_name=IMG)
        svg = await make_participant(server, token, code="H02", display_name=SVG)
        script = await make_participant(server, token, code="H03", display_name=SCRIPT)
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        context = await browser.new_context(viewport={"width": 1280, "height": 800})
        await context.add_init_script(WATCH)
        errors: list[str] = []
        outside: list[str] = []
        pages: list[Page] = []
        SHOTS.mkdir(exist_ok=True)

        async def visit(path: str) -> Page:
            page = await open_page(context, f"{server.url}{path}", errors, outside)
            pages.append(page)
            return page

        robot = await visit("/robot")
        # The kiosk: the picker shows pictures and initials (issue 23, item 9), the confirmation
        # the name; starting the run speaks it.
        kiosk = await visit("/kiosk")
        await expect(kiosk.locator("#people")).to_contain_text(f"{IMG[0]}.")
        await expect(kiosk.locator("#people")).not_to_contain_text(IMG)
        await kiosk.click(f'#people [data-participant="{img}"]')
        await expect(kiosk.locator("#start-text")).to_have_text(f"Start week 1, run 1, {IMG}?")
        await kiosk.click("#go")
        await expect(kiosk.locator("#subtitle")).to_contain_text("Week 1, run 1")
        async with server.client(token=token) as control, server.client(kiosk=True) as screen:
            await control.call("session.start", participant_id=svg, week=5, run=3)
            await screen.call("nonogram.start", participant_id=script)
            await server.advance(2)

            # The tablet, signed in as an admin (whose token the XSS was after).
            tablet = await visit("/teach")
            await sign_in(tablet, Role.ADMIN)
            tabs = tablet.locator("#tabs")
            for name in (IMG, SVG, SCRIPT):
                await expect(tabs).to_contain_text(name)
            await tablet.click("#overview-toggle")
            overview = tablet.locator("#overview")
            await expect(overview.locator("button")).to_have_count(3)  # the puzzles' card: no name
            for name in (IMG, SVG):
                await expect(overview).to_contain_text(name)
            await tablet.screenshot(path=SHOTS / "xss-teach.png")
            await overview.locator("button").filter(has_text=SVG).click()
            await expect(tablet.locator("#who")).to_have_text(SVG)
            await tabs.locator("button").filter(has_text=SCRIPT).click()
            await expect(tablet.locator("#watch-who")).to_contain_text(SCRIPT)
            await tabs.locator("button").filter(has_text=IMG).click()
            await expect(tablet.locator("#who")).to_have_text(IMG)
            await tablet.click('[data-action="social/positive"]')  # the robot may say the name
            await server.advance(3)
            await robot.screenshot(path=SHOTS / "xss-robot.png")

            for path in ("/nonogram", "/companion"):  # the other kiosks' pickers: initials
                picker = await visit(path)
                await expect(picker.locator("#people button")).to_have_count(3)
                for name in (IMG, SVG):
                    await expect(picker.locator("#people")).not_to_contain_text(name)

            people = await visit("/participants")  # staff's list: the names as text
            await sign_in(people, Role.INSTRUCTOR)
            for name in (IMG, SVG, SCRIPT):
                await expect(people.locator("#list")).to_contain_text(name)
            await people.locator("#list button").first.click()
            await expect(people.locator("#edit-title")).to_contain_text("'s picture")
            await people.screenshot(path=SHOTS / "xss-participants.png")

            research = await visit("/research")
            await sign_in(research, Role.RESEARCHER)
            await expect(research.locator("#dist-chart .u-title")).to_be_visible()
            for view in ("compare", "curves", "replay", "tutor", "companion", "exports"):
                await research.click(f'nav [data-view="{view}"]')
                await research.wait_for_timeout(300)
            await research.screenshot(path=SHOTS / "xss-research.png")

            for page in pages:
                assert await page.evaluate("window.__xss") is None, page.url
                assert await page.evaluate("window.__violations") == [], page.url
        await browser.close()
        assert errors == []
        assert outside == []
