"""The instructor's tablet as issue 23 found it, in Chromium at the three sizes, with axe-core.

One server and one browser for the whole walk: sign in, an empty tablet, a C25K session with its
first suggestion, the overview beside a puzzle session, stopping the run, and after it ended.
"""

from __future__ import annotations

import pytest
from playwright.async_api import Page, async_playwright, expect

from app.auth.models import Role
from tests.browser.axe import at_every_size
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.browser.test_pages import local_only
from tests.conftest import STAFF
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser

SMALL = {"pre_level": "easy", "interaction": ["easy"], "post_level": "easy"}
# The style headers whose word takes more than one line, or sticks out of its column.
WORDS_BROKEN = """() => [...document.querySelectorAll('#grid span.head, #grid .sty')]
  .filter((head) => head.offsetParent).filter((head) => {
  const range = document.createRange();
  range.selectNodeContents(head.lastChild);
  const lines = new Set([...range.getClientRects()].map((r) => Math.round(r.top)));
  return lines.size !== 1 || range.getBoundingClientRect().width > head.clientWidth + 0.5;
}).map((head) => head.textContent.trim())"""

# The card's and the grid's buttons whose words do not fit in them.
CUT_OFF = """() => [...document.querySelectorAll('#card button, #grid button')]
  .filter((b) => b.offsetParent && (b.scrollWidth > b.clientWidth + 0.5
    || b.scrollHeight > b.clientHeight + 0.5))
  .map((b) => b.textContent.trim())"""


async def sign_in(tablet: Page, url: str) -> None:
    await tablet.goto(f"{url}/teach")
    email, password = STAFF[Role.INSTRUCTOR]
    await tablet.get_by_label("Email").fill(email)  # labelled fields, not placeholders (item 18)
    await tablet.get_by_label("Password").fill(password)
    await tablet.click("#login button")


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_tablet_through_a_session(database_url: str) -> None:
    async with (
        running_server(database_url, nonogram=SMALL) as server,
        async_playwright() as playwright,
    ):
        token = await server.token(Role.INSTRUCTOR)
        jo = await make_participant(server, token, code="T01", display_name="Jo")
        kim = await make_participant(server, token, code="T02", display_name="Kim")
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        tablet = await browser.new_page(viewport={"width": 1280, "height": 800})
        outside: list[str] = []
        local_only(tablet, server.url, outside)
        SHOTS.mkdir(exist_ok=True)

        await tablet.goto(f"{server.url}/teach")
        assert await at_every_size(tablet, "teach-sign-in") == {}
        await tablet.get_by_label("Email").fill(STAFF[Role.INSTRUCTOR][0])
        await tablet.get_by_label("Password").fill("not the password")
        await tablet.click("#login button")
        await expect(tablet.locator("#login-error")).to_have_text("Wrong email or password.")
        await sign_in(tablet, server.url)
        await expect(tablet.locator("#empty")).to_be_visible()
        # Who is signed in, and sign-out asks twice (item 8).
        await expect(tablet.locator("#whoami")).to_contain_text("instructor")
        await tablet.click("#signout")
        await expect(tablet.locator("#signout")).to_have_text("Tap again: sign out")
        await expect(tablet.locator("#empty")).to_be_visible()  # still signed in
        assert await at_every_size(tablet, "teach-empty") == {}

        async with server.client(token=token) as control:
            started = await control.call("session.start", participant_id=jo)
            jo_session = started["session_id"]
        await server.advance(1)
        await expect(tablet.locator("#who")).to_have_text("Jo")
        # The warm-up's walk: its other styles are whole words ("as sympathetic" was cut to "as
        # sympathet" at 1280 px), and no action of the grid is cut off at any tablet width
        # ("Sympathise / Challenge" was, in three columns from 1101 to 1269 px).
        await expect(tablet.locator("#restyle button")).to_have_count(3)
        # Upright too: at 800x1280 three columns of 280 px cut "Not now" to "Not no" and ten
        # of the grid's words.
        for width, height in (
            *((1280, 800), (1279, 800), (1200, 800), (1101, 800), (1024, 600)),
            *((800, 1280), (768, 1024), (834, 1194)),
        ):
            await tablet.set_viewport_size({"width": width, "height": height})
            assert await tablet.evaluate(CUT_OFF) == [], width
            assert await tablet.evaluate("document.documentElement.scrollWidth - innerWidth") <= 0
        await tablet.set_viewport_size({"width": 800, "height": 1280})
        await tablet.screenshot(path=SHOTS / "teach-walk-800x1280.png")
        await tablet.set_viewport_size({"width": 1280, "height": 800})
        # Nothing suggested yet: the card asks for an example (item 4; issue 33, item 8).
        await tablet.click("#accept")  # the warm-up walk's style
        await server.advance(1)
        await expect(tablet.locator("#card-empty")).to_contain_text(
            "Show me: initiate what you would do"
        )
        # Readiness in words: what is counted over how long, not "per min (0 min)" (item 5).
        readiness = tablet.locator("#readiness")
        await expect(readiness).to_contain_text("accepted: no answers yet")
        await expect(readiness).to_contain_text("your actions a minute (this first minute)")
        await expect(readiness).not_to_contain_text("0 min")
        empty_card = await tablet.locator("#card").bounding_box()
        grid_empty = await tablet.locator("#grid").bounding_box()
        assert await at_every_size(tablet, "teach-live") == {}

        # A suggestion arrives: the card keeps its size and the grid stays put (item 5). Shown
        # the time left three times, 25 s apart, the robot offers it at that rhythm, not as an
        # echo of the last tap (after a single tap it offered it 5 s later, then every 12.5 s,
        # each timeout teaching it more of the same).
        for _ in range(2):
            await tablet.click('[data-action="time/positive"]')
            await server.advance(25)
            await expect(tablet.locator("#card-body")).to_be_hidden()
        await tablet.click('[data-action="time/positive"]')
        for _ in range(120):
            await server.advance(1)
            if await tablet.locator("#card-body").is_visible():
                break
        await expect(tablet.locator("#card-body")).to_be_visible()
        full_card = await tablet.locator("#card").bounding_box()
        grid_full = await tablet.locator("#grid").bounding_box()
        assert empty_card and full_card and grid_empty and grid_full
        assert full_card["height"] == empty_card["height"]
        assert grid_full["y"] == grid_empty["y"]
        back_off = await tablet.locator('[data-action="back_off/neutral"]').bounding_box()
        assert back_off and back_off["y"] + back_off["height"] <= 800  # the last row is on screen
        # Why, in the instructor's words; the learner's figures one tap away (item 4).
        await expect(tablet.locator("#card-why")).to_contain_text("You chose a cue about time")
        await expect(tablet.locator("#card-why")).to_contain_text("Now Jo: ")
        await expect(tablet.locator("#card-why")).not_to_contain_text("threshold")
        await expect(tablet.locator("#card-numbers-text")).to_be_hidden()
        await tablet.click("#card-numbers summary")
        await expect(tablet.locator("#card-numbers-text")).to_contain_text("threshold")
        assert await at_every_size(tablet, "teach-suggestion") == {}
        # Down to a 360 px phone, nothing wider than the screen (item 6), and the grid's style
        # headers never break inside a word ("challengin/g" did): each on one line, in its column.
        for width, height in ((390, 844), (360, 740)):
            await tablet.set_viewport_size({"width": width, "height": height})
            assert await tablet.evaluate(WORDS_BROKEN) == [], width
        wider = await tablet.evaluate("document.documentElement.scrollWidth - innerWidth")
        await tablet.screenshot(path=SHOTS / "teach-suggestion-360x740.png")
        await tablet.set_viewport_size({"width": 1280, "height": 800})
        assert wider <= 0

        # Refused, and the learner would act nowhere again (as one refusal of the only moment it
        # had learned leaves it: the server says `needs_examples`): the card does not ask to be
        # shown from scratch after it has suggested here (it flipped back to "Show me", as if
        # the robot had forgotten everything).
        await tablet.click("#refuse")
        engine = server.app.state.engine
        engine.needs_examples = lambda: True  # what the learner says after such a refusal
        await server.advance(1)
        await expect(tablet.locator("#card-empty")).to_have_text(
            "No suggestion right now. Initiate an action when you want one."
        )
        del engine.needs_examples

        # Keyboard focus on a tab survives five seconds of 2 Hz updates (item 18).
        await tablet.locator("#tabs button").first.focus()
        focused = await tablet.evaluate_handle("document.activeElement")
        await server.advance(5)
        assert await tablet.evaluate(
            "(el) => el === document.activeElement && el.isConnected", focused
        )

        # A puzzle session beside it: its overview card has a name and says what it is (item 7).
        async with server.client(token=token) as control:
            await control.call("nonogram.start", participant_id=kim)
        await server.advance(1)
        await tablet.click("#overview-toggle")
        cards = tablet.locator("#overview button")
        await expect(cards).to_have_count(2)
        kim_card = tablet.locator("#overview button", has_text="Kim")
        await expect(kim_card).to_contain_text("puzzles")
        await expect(kim_card).not_to_contain_text("bpm")
        await expect(kim_card).not_to_contain_text("supervised")
        assert await at_every_size(tablet, "teach-overview") == {}

        # The C25K run can be stopped from the tablet, with a second tap (item 1).
        await tablet.click("#overview button >> text=Jo")
        await tablet.click("#stop")
        await expect(tablet.locator("#stop")).to_have_text("Tap again: stop Jo's run")
        await tablet.click("#stop")
        await server.advance(1)
        await expect(tablet.locator("#mode-now")).to_contain_text("ended")
        # An ended session offers nothing to initiate (item 8).
        await expect(tablet.locator('[data-action="time/positive"]')).to_be_disabled()
        await expect(tablet.locator("#grid-note")).to_have_text(
            "The session has ended: nothing to initiate."
        )
        assert jo_session not in server.app.state.engine.live
        # The live panel says it ended and drops its last figures (they were shown on as live).
        await expect(tablet.locator("#segment")).to_have_text("ended")
        for figure in ("segment-left", "hr", "speed", "robot", "sensors"):
            await expect(tablet.locator(f"#{figure}")).to_have_text("–")
        # Its counts stay; no Undo, and no readiness advice for a session that is over.
        await expect(tablet.locator('[data-stat="you initiated"]')).to_have_text("3")
        await expect(tablet.locator("#undo")).to_be_hidden()
        await expect(tablet.locator("#readiness")).to_be_empty()
        assert await at_every_size(tablet, "teach-ended") == {}
        await browser.close()
        assert outside == []
