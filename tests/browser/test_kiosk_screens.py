"""The participants' screens as issue 23 found them: /kiosk, /nonogram, /companion and /robot in
Chromium at the three sizes, with axe-core, on one server and one browser."""

from __future__ import annotations

import pytest
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from tests.browser.axe import at_every_size
from tests.browser.chromium import ARGS, CHROMIUM
from tests.browser.test_pages import local_only
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser

SMALL = {"pre_level": "easy", "interaction": ["easy"], "post_level": "easy"}
# Week 1 run 1: a 5 min warm-up, 8 x (1 min run + 1.5 min walk), a 5 min cool-down = 30 min.
WEEK_1_RUN_1 = "of 30:00"


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_kiosks_for_a_nervous_beginner(database_url: str) -> None:
    async with (
        running_server(database_url, virtual_robot=True, nonogram=SMALL) as server,
        async_playwright() as playwright,
    ):
        token = await server.token(Role.INSTRUCTOR)
        jo = await make_participant(server, token, code="T01", display_name="Jo", icon="otter")
        kim = await make_participant(server, token, code="T02", display_name="Kim", icon="owl")
        ali = await make_participant(server, token, code="T03", display_name="Ali", icon="bee")
        sam = await make_participant(server, token, code="T04", display_name="Sam", icon="frog")
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        outside: list[str] = []
        kiosk = await browser.new_page(viewport={"width": 1024, "height": 600})
        robot = await browser.new_page(viewport={"width": 1280, "height": 800})
        for page in (kiosk, robot):
            local_only(page, server.url, outside)
        await robot.goto(f"{server.url}/robot")
        assert await at_every_size(robot, "robot-waiting") == {}

        async with server.client(token=token) as control:
            await control.call("nonogram.start", participant_id=kim)
            await kiosk.goto(f"{server.url}/kiosk")
            # Pictures and initials, no names (item 9); Kim is busy and not offered (item 11).
            jo_button = kiosk.locator(f'#people [data-participant="{jo}"]')
            await expect(jo_button.locator("img")).to_have_attribute(
                "src", "/static/vendor/twemoji/otter.svg"
            )
            await expect(kiosk.locator("#people")).not_to_contain_text("Jo")
            await expect(jo_button).to_have_text("J.")
            kim_button = kiosk.locator(f'#people [data-participant="{kim}"]')
            await expect(kim_button).to_be_disabled()
            await expect(kim_button).to_contain_text("in a session now")
            loaded = await kiosk.evaluate(
                "[...document.querySelectorAll('#people img')].every((i) => i.naturalWidth > 0)"
            )
            assert loaded  # every picture is there
            assert await at_every_size(kiosk, "kiosk-pick") == {}

            # The confirm step says which week and run (item 12).
            await jo_button.click()
            await expect(kiosk.locator("#start-text")).to_have_text("Start week 1, run 1, Jo?")
            assert await at_every_size(kiosk, "kiosk-confirm") == {}
            # Someone started Jo meanwhile: plain words with her name, no number (item 11).
            started = await control.call("session.start", participant_id=jo)
            await kiosk.click("#go")
            said = kiosk.locator("#start-text")
            await expect(said).to_have_text(
                "Jo, you are already in a session. If that is not right, please ask the instructor."
            )
            await expect(kiosk.locator("#go")).to_have_count(0)  # no Start to tap again
            await kiosk.click("#back")
            await control.call("session.stop", session_id=started["session_id"])

            await kiosk.reload()
            await kiosk.click(f'#people [data-participant="{jo}"]')
            await kiosk.click("#go")
            await expect(kiosk.locator("#subtitle")).to_contain_text("Week 1, run 1")
            sid = next(iter(server.app.state.engine.live))
            await server.advance(2)
            # Where the whole run is, not only this part (item 12).
            await expect(kiosk.locator("#overall-text")).to_contain_text(WEEK_1_RUN_1)
            # The first cue names the warm-up and counts down nothing (item 3); nobody styles
            # it on a tablet, so it runs when its 6 s are up.
            await server.advance(6)
            await expect(kiosk.locator("#subtitle")).to_contain_text("warm-up")
            await expect(kiosk.locator("#subtitle")).not_to_contain_text("Three")
            assert await at_every_size(kiosk, "kiosk-run") == {}

            # The faces close by themselves 30 s after the question (item 10)...
            check = {"session_id": sid, "action_type": "check_user", "style": "sympathetic"}
            await control.call("action.initiate", **check)
            await expect(kiosk.locator("#pre")).to_be_visible()
            assert await at_every_size(kiosk, "kiosk-pre") == {}
            await server.advance(29)
            await expect(kiosk.locator("#pre")).to_be_visible()
            await server.advance(3)
            await expect(kiosk.locator("#pre")).to_be_hidden()
            # ... and on an answer, which gets a reply in kind (item 12).
            await server.advance(20)
            await control.call("action.initiate", **check)
            await kiosk.click('#pre [data-answer="not_great"]')
            await expect(kiosk.locator("#pre")).to_be_hidden()
            await expect(kiosk.locator("#subtitle")).to_contain_text(
                "Thank you for telling me, Jo."
            )
            # A line leaves the screen 10 s into the run after it came (one with the time to go
            # stood 70 s under a countdown that said otherwise).
            await server.advance(11)
            await expect(kiosk.locator("#subtitle")).not_to_contain_text("Thank you for telling")

            # "Three, two, one, run!" a word a second, "run" as the run begins (item 3): the
            # warm-up is 0-300 s.
            elapsed = server.app.state.engine.live[sid].elapsed
            await server.advance(297.2 - elapsed)
            await expect(kiosk.locator("#subtitle")).to_have_text("Three…")
            await expect(kiosk.locator("#segment")).to_have_text("warm-up")
            await server.advance(3)
            await expect(kiosk.locator("#subtitle")).to_have_text("Three, two, one, run!")
            await expect(kiosk.locator("#segment")).to_have_text("run")

            # Stopped: said so, and a way back to the start (item 12).
            await control.call("session.stop", session_id=sid)
            await expect(kiosk.locator("#subtitle")).to_have_text(
                "This run has stopped. Thank you, Jo!"
            )
            await expect(kiosk.locator("#home")).to_be_visible()
            await expect(kiosk.locator("#now")).to_be_hidden()  # no part's clock runs on
            await expect(kiosk.locator("#overall-text")).to_contain_text(WEEK_1_RUN_1)
            assert await at_every_size(kiosk, "kiosk-ended") == {}
            # After a restart that took the session with it, the kiosk goes back too.
            await kiosk.evaluate("sessionStorage.setItem('session', '9999')")
            await kiosk.reload()
            await expect(kiosk.locator("#home")).to_be_visible()
            await kiosk.click("#home")
            await expect(kiosk.locator(f'#people [data-participant="{jo}"]')).to_be_enabled()

            # The puzzles and the companion ask before they start (item 14), the puzzles with
            # how to play.
            await kiosk.goto(f"{server.url}/nonogram")
            await kiosk.click(f'#people [data-participant="{ali}"]')
            await expect(kiosk.locator("#start-text")).to_have_text("Start the puzzles, Ali?")
            await expect(kiosk.locator("#start-confirm")).to_contain_text("Tap a square to fill it")
            tutored = {r.participant_id for r in server.app.state.tutors.live.values()}
            assert ali not in tutored  # nothing started on the first tap
            assert await at_every_size(kiosk, "nonogram-confirm") == {}
            await kiosk.click("#go")
            await expect(kiosk.locator("#where")).to_contain_text("Puzzle 1 of 3")
            await expect(kiosk.locator("#how-to")).to_contain_text("Each number says")
            assert await at_every_size(kiosk, "nonogram-play") == {}

            await kiosk.goto(f"{server.url}/companion")
            await kiosk.click(f'#people [data-participant="{sam}"]')
            await expect(kiosk.locator("#start-text")).to_have_text("Start the activities, Sam?")
            busy = {r.participant_id for r in server.app.state.companions.live.values()}
            assert sam not in busy  # nothing started on the first tap
            assert await at_every_size(kiosk, "companion-confirm") == {}
            await kiosk.click("#go")
            # the menu, or what the robot chose (it picks half the time, paper 002)
            await expect(kiosk.locator("#choose:not(.hidden), #show:not(.hidden)")).to_have_count(1)
            assert await at_every_size(kiosk, "companion-started") == {}
        await browser.close()
        assert outside == []
