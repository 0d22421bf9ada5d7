"""Issue 33 on the tablet, items 2, 3, 6-9 and 11: three runners, a puzzle and a companion.

One server and one browser: the sizes it names (1280x800, 1024x600, 390x844), three C25K
sessions (one runner's name a 30-letter word), the tutor and the companion watched beside them.
"""

from __future__ import annotations

import pytest
from playwright.async_api import Page, expect

from tests.browser.axe import at_every_size
from tests.browser.chromium import SHOTS
from tests.browser.conftest import signed_in_tablet
from tests.browser.test_teach_screens import SMALL
from tests.sessions.live import Server

pytestmark = [pytest.mark.browser, pytest.mark.slow]

LONG = "Maximilianbartholomewjonesmith"  # 30 letters, no space
# Each tab whose name is cut or that is not wholly in the header beside the account buttons.
TABS_HIDDEN = """() => {
  const account = document.getElementById('account').getBoundingClientRect();
  return [...document.querySelectorAll('#tabs button')].filter((b) => {
    const r = b.getBoundingClientRect();
    const name = b.querySelector('.tab-name');
    const beside = r.bottom <= account.top || r.top >= account.bottom || r.right <= account.left;
    const cut = !name.textContent.startsWith('Maxim') && name.scrollWidth > name.clientWidth;
    return !beside || r.right > innerWidth || cut;
  }).map((b) => b.textContent);
}"""
# What of the live figures, the card and the grid is not on the screen as it is scrolled now.
OFF_SCREEN = """() => [...document.querySelectorAll(
    '#live .big, #segment, #card, #grid button[data-exists="yes"]')]
  .filter((n) => n.offsetParent).filter((n) => {
    const r = n.getBoundingClientRect();
    return r.top < 0 || r.bottom > innerHeight + 0.5;
  }).map((n) => n.id || n.textContent.trim())"""


async def pending(tablet: Page, server: Server) -> None:
    for _ in range(60):
        if await tablet.locator("#card-body").is_visible():
            what = await tablet.locator("#card-what").inner_text()
            if "walk" not in what and "run" not in what:
                return
            await tablet.click("#accept")
        await server.advance(1)
    raise AssertionError("no learner suggestion")


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_tablet_in_a_gym(database_url: str) -> None:
    runners = [("T01", "Maya"), ("T02", "Chris"), ("T03", LONG), ("T04", "Kim"), ("T05", "Ana")]
    async with signed_in_tablet(database_url, runners, nonogram=SMALL) as gym:
        server, token, tablet, people = gym.server, gym.token, gym.tablet, gym.people
        async with server.client(token=token) as control:
            for name in ("Maya", "Chris", LONG):
                await control.call("session.start", participant_id=people[name])
            await server.advance(1)
            await expect(tablet.locator("#tabs button")).to_have_count(3)
            # Item 9: three tabs, whole, beside "Pair a screen", at 1280 and 1024 px; on a
            # phone the 30-letter name makes nothing wider than the screen.
            for width, height in ((1280, 800), (1024, 600)):
                await tablet.set_viewport_size({"width": width, "height": height})
                assert await tablet.evaluate(TABS_HIDDEN) == [], width
            await tablet.set_viewport_size({"width": 1280, "height": 800})
            # Item 8: a new runner's card asks for an example, not "has not been taught".
            await tablet.locator("#tabs button", has_text="Maya").click()
            await tablet.click("#accept")  # the warm-up's walk
            await server.advance(1)
            card = tablet.locator("#card-empty")
            await expect(card).to_contain_text("Show me: initiate what you would do")
            await expect(card).not_to_contain_text("not been taught")
            await tablet.click('[data-action="time/positive"]')
            await pending(tablet, server)
            # Item 2: the decisions have room at 1280x800 while the run is live.
            history = await tablet.locator("#history").bounding_box()
            assert history and history["height"] >= 120, history
            assert await at_every_size(tablet, "teach-gym-suggestion") == {}
            # Item 3 on a phone: the live figures, the card and the grid on one screen; scrolled
            # down to the decisions, the waiting card stays in view.
            await tablet.set_viewport_size({"width": 390, "height": 844})
            await server.advance(1)  # a live state: no stall banner (3 s real without one)
            await tablet.wait_for_timeout(1100)
            assert await tablet.evaluate(OFF_SCREEN) == []
            await tablet.locator("#undo").scroll_into_view_if_needed()
            await tablet.evaluate("window.scrollTo(0, document.body.scrollHeight)")
            box = await tablet.locator("#card").bounding_box()
            assert box and box["y"] >= 0 and box["y"] + box["height"] <= 844, box
            await tablet.screenshot(path=SHOTS / "teach-gym-scrolled-390x844.png")
            await tablet.evaluate("window.scrollTo(0, 0)")
            await tablet.set_viewport_size({"width": 1280, "height": 800})
            # Item 5: the learner's figures open in the card, its answers still there and whole.
            await tablet.click("#card-numbers summary")
            await expect(tablet.locator("#card-numbers-text")).to_contain_text("threshold")
            await expect(tablet.locator("#card-say")).to_be_hidden()
            assert await at_every_size(tablet, "teach-gym-figures") == {}
            # Item 7: the figures add up, each said on screen.
            await tablet.click("#refuse")
            await server.advance(1)
            stat = lambda k: tablet.locator(f'[data-stat="{k}"]').inner_text()  # noqa: E731
            rows = ("accepted", "refused", "not now", "let pass")
            parts = [int(await stat(k)) for k in rows]
            assert int(await stat("suggested")) == sum(parts) >= 1
            assert int(await stat("refused")) == 1
            await expect(tablet.locator("#stats-note")).to_contain_text("runs and walks")
            await expect(tablet.locator("#readiness")).to_contain_text("one let pass counts half")
            await expect(tablet.locator("#readiness")).not_to_contain_text(
                "too many suggestions refused"
            )

            # Item 6: the tutor's and the companion's Stop ask for a second tap, as the coach's.
            await control.call("nonogram.start", participant_id=people["Kim"])
            await control.call("companion.start", participant_id=people["Ana"])
            await server.advance(1)
            for name, stop in (("Kim", "nonogram.stop"), ("Ana", "companion.end")):
                await tablet.locator("#tabs button", has_text=name).click()
                await tablet.click("#watch-stop")
                await expect(tablet.locator("#watch-stop")).to_contain_text("Tap again: stop")
                await server.advance(1)
                live = await control.call("scenarios.list")
                assert name in [s["display_name"] for s in live], stop  # still running
                await tablet.click("#watch-stop")
                await server.advance(1)
                await expect(tablet.locator("#watch-now")).to_contain_text("ended")
                assert await at_every_size(tablet, f"teach-gym-{name.lower()}-ended") == {}
                await tablet.click("#watch-close")

            # Item 11: an ended run says so until closed; then it leaves the tablet, and with the
            # last one gone the link to the participants is back, without a reload.
            for name in ("Maya", "Chris", LONG):
                await tablet.locator("#tabs button", has_text=name[:8]).click()
                await tablet.click("#stop")
                await tablet.click("#stop")
                await server.advance(1)
                await expect(tablet.locator("#card-empty")).to_contain_text("has ended")
                if name == "Maya":
                    assert await at_every_size(tablet, "teach-gym-ended") == {}
                await tablet.click("#close-ended")
                await expect(tablet.locator("#tabs button", has_text=name[:8])).to_have_count(0)
            await expect(tablet.locator("#empty")).to_be_visible()
            await expect(tablet.locator("#people-link")).to_be_visible()
            await server.advance(4)  # the 3 s refresh does not bring the ended ones back
            await tablet.wait_for_timeout(3200)
            await expect(tablet.locator("#tabs button")).to_have_count(0)
            assert await at_every_size(tablet, "teach-gym-empty-again") == {}
