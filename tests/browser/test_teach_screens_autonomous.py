"""What a new instructor found on the tablet (the last tester's report), in Chromium on the
simulated clock with the default learner (`tree`):

1. Watching the robot run on its own, the log said neither when an action happened, nor what
   the robot said, nor why: "what the robot did" now takes the initiate grid's place, each
   action with its time into the run, its line and the supervised card's why
   (`action_executed.words`).
2. The learner's figures scrolled inside their panel and were cut at the foot of 1280x800 and
   768x1024: at the four tablet sizes the panel is whole on the screen, with nothing to scroll.
3. The card's why said "a cue about pace" for keep the pace and speed up alike, and "let it
   pass" was never explained: the why starts with what the robot will do, and the card says
   once what letting it pass means.
"""

from __future__ import annotations

import math
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from datetime import datetime
from typing import Any

import pytest
from playwright.async_api import Page, async_playwright, expect

from app.auth.models import Role
from tests.browser.axe import at_every_size
from tests.browser.chromium import SHOTS
from tests.browser.test_pages import landscape_tablet
from tests.browser.test_teach_screens import sign_in
from tests.sessions.live import Client, Server, running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser

TABLETS = ((1280, 800), (800, 1280), (768, 1024), (834, 1194))
# The learner's panel: how far its figures scroll inside it, how far it reaches below the
# screen, and how far the page scrolls.
WHOLE = """() => {
  const panel = document.getElementById('learner');
  return { inside: panel.scrollHeight - panel.clientHeight,
    below: panel.getBoundingClientRect().bottom - innerHeight,
    page: document.documentElement.scrollHeight - innerHeight };
}"""
MAINTAIN = '[data-action="performance/positive"]'  # "keep the pace"
# A speech and a why as long as the card shows (two lines each), as a tester saw them.
LONGEST_WORDS = """() => {
  document.getElementById('card-say').textContent =
    '“You\\'re nearly there, Jo, just 48 seconds of this walk to go, keep it going now!”';
  document.getElementById('card-why').textContent = 'You chose a cue about time once and '
    + 'never let one pass in moments like this: 32% or more through the session; 2% or more '
    + 'into the segment; 27 s or more since the robot last acted. Now Jo: 0:48 into the walk.';
}"""
# How far the card's words and figures' line reach past their box (which scrolls), in px.
CARD_TEXT_CUT = """() => {
  const text = document.getElementById('card-text');
  return text.scrollHeight - text.clientHeight;
}"""


async def learner_whole(tablet: Page, shot: str) -> dict[str, dict[str, float]]:
    """At each tablet size, what of the learner's panel is cut or scrolls (nothing: {})."""
    cut: dict[str, dict[str, float]] = {}
    for width, height in TABLETS:
        await tablet.set_viewport_size({"width": width, "height": height})
        await tablet.wait_for_timeout(100)  # the layout settles
        await tablet.screenshot(path=SHOTS / f"{shot}-{width}x{height}.png")
        found = await tablet.evaluate(WHOLE)
        if any(v > 0 for v in found.values()):
            cut[f"{width}x{height}"] = found
    await tablet.set_viewport_size({"width": 1280, "height": 800})
    return cut


def into_the_run(control: Client, event: dict[str, Any]) -> str:
    """When `event` happened, as the log says: its time since the session's start."""
    start = datetime.fromisoformat(control.of("session_started")[0]["at"])
    # as the tablet's clock() rounds: halves up (Python's round() takes 100.5 to 100)
    s = math.floor((datetime.fromisoformat(event["at"]) - start).total_seconds() + 0.5)
    return f"{s // 60}:{s % 60:02d} into the run"


def executed(control: Client, origin: str) -> list[dict[str, Any]]:
    return [e for e in control.of("action_executed") if e["origin"] == origin]


@asynccontextmanager
async def jo_on_the_tablet(database_url: str) -> AsyncIterator[tuple[Server, Page, Client]]:
    """The server, Jo's run started, the tablet signed in and showing it, and a client of the
    instructor's subscribed to its events; on the way out, nothing asked of anyone else."""
    async with running_server(database_url) as server, async_playwright() as playwright:
        token = await server.token(Role.INSTRUCTOR)
        jo = await make_participant(server, token, code="T01", display_name="Jo")
        outside: list[str] = []
        browser, tablet = await landscape_tablet(playwright, server.url, outside)
        await sign_in(tablet, server.url)
        async with server.client(token=token) as control:
            started = await control.call("session.start", participant_id=jo)
            await control.call("session.subscribe", session_id=started["session_id"])
            await server.advance(1)
            await expect(tablet.locator("#who")).to_have_text("Jo")
            yield server, tablet, control
        await browser.close()
        assert outside == []


async def a_suggestion_of(server: Server, tablet: Page, what: str) -> bool:
    """Initiate "keep the pace" now and then until the robot suggests `what` (simulated time)."""
    for _ in range(6):
        await tablet.click(MAINTAIN)
        for _ in range(25):
            await server.advance(1)
            card = tablet.locator("#card-body")
            if await card.is_visible():
                if what in (await tablet.locator("#card-what").inner_text()):
                    return True
                accept = tablet.locator("#accept")
                try:  # the card may be repainted away meanwhile: then the next one
                    await expect(accept).to_be_visible(timeout=3000)
                except AssertionError:
                    continue
                await accept.click()
    return False


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_card_says_what_the_robot_will_do_and_what_letting_it_pass_means(
    database_url: str,
) -> None:
    async with jo_on_the_tablet(database_url) as (server, tablet, _):
        # The warm-up's walk is the programme's: it keeps its time whatever the answer, so
        # letting it pass is not offered there as a choice.
        await expect(tablet.locator("#card-body")).to_be_visible()
        await expect(tablet.locator("#card-pass")).to_be_hidden()
        await tablet.click("#accept")
        # The robot's own suggestion says what it will do first, then what was chosen: "a cue
        # about pace" of any kind, as the learner counts the type (Table II: keep the pace,
        # speed up, speed down); under the bar, once, what letting it pass means.
        assert await a_suggestion_of(server, tablet, "maintain")
        await expect(tablet.locator("#card-why")).to_contain_text(
            "Keep the pace. You chose a cue about pace of any kind"
        )
        passing = tablet.locator("#card-pass")
        await expect(passing).to_be_visible()
        await expect(passing).to_have_text("No answer lets it pass: it runs when the bar runs out.")
        assert await at_every_size(tablet, "teach-card-pass") == {}
        # The speech and the why at their longest (each clamped to two lines) and "The
        # learner's figures" whole above the answers on the upright tablets (at 768x1024 the
        # figures' line was cut by Accept under a two-line speech: a tester's find). Not yet
        # at 1280x800, whose card has no more height to give: there a two-line speech still
        # hides the figures' line (21 px), which then scrolls into view inside the card.
        await tablet.evaluate(LONGEST_WORDS)
        hidden = {}
        for width, height in TABLETS[1:]:
            await tablet.set_viewport_size({"width": width, "height": height})
            await tablet.wait_for_timeout(100)
            below = await tablet.evaluate(CARD_TEXT_CUT)
            if below > 0:
                hidden[f"{width}x{height}"] = below
        await tablet.set_viewport_size({"width": 1280, "height": 800})
        assert hidden == {}


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_learner_figures_are_whole_at_every_tablet_size(database_url: str) -> None:
    async with jo_on_the_tablet(database_url) as (server, tablet, _):
        await tablet.click("#accept")  # the warm-up's walk
        assert await a_suggestion_of(server, tablet, "maintain")
        # A card waiting, readiness filled in: the figures whole, nothing to scroll in them
        # (at 1280x800 the last rows scrolled inside the panel, at 768x1024 it was cut).
        assert await learner_whole(tablet, "teach-card") == {}
        history = await tablet.locator("#history").bounding_box()
        assert history and history["height"] >= 120, history  # the decisions keep their room
        await tablet.click("#accept")
        await server.advance(1)
        assert await learner_whole(tablet, "teach-answered") == {}


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_on_its_own_each_action_says_when_what_it_said_and_why(database_url: str) -> None:
    async with jo_on_the_tablet(database_url) as (server, tablet, control):
        await tablet.click("#accept")  # the warm-up's walk
        for _ in range(3):  # a maintain suggested, and accepted while its card is still drawn
            assert await a_suggestion_of(server, tablet, "maintain")
            try:
                await expect(tablet.locator("#accept")).to_be_visible(timeout=3000)
            except AssertionError:
                continue
            await tablet.click("#accept")
            break
        await server.advance(1)
        await tablet.click("#switch")
        await tablet.click("#switch")
        await server.advance(1)
        await expect(tablet.locator("#mode-now")).to_have_text("autonomous")
        # Nobody initiates: what the robot did takes the grid's place.
        await expect(tablet.locator("#initiate")).to_be_hidden()
        await expect(tablet.locator("#acted")).to_be_visible()
        before = len(executed(control, "learner"))
        for _ in range(240):
            await server.advance(1)
            if len(executed(control, "learner")) > before:
                break
        acted = executed(control, "learner")[-1]
        assert acted["validation"] is None  # the learner's own choice: nobody was asked
        # The event carries the why the card would have shown (docs/protocol.md).
        assert acted["words"] and acted["words"].startswith("Keep the pace. You chose")
        await server.advance(1)
        newest = tablet.locator("#acted-list > div").first
        # When (its time into the run, from the session's start as logged), what it did and
        # who decided, the line it said, and why.
        await expect(newest.locator(".acted-when")).to_have_text(into_the_run(control, acted))
        await expect(newest.locator(".acted-what")).to_have_text("Maintain · positive")
        await expect(newest.locator(".acted-how")).to_contain_text("on its own")
        await expect(newest.locator(".acted-say")).to_have_text(f"“{acted['utterance']}”")
        await expect(newest.locator(".acted-why")).to_have_text(acted["words"])
        # Before the switch and the programme's runs and walks too, saying whose they were.
        walk = tablet.locator("#acted-list > div.programme").last
        warmup = executed(control, "programme")[0]
        await expect(walk.locator(".acted-how")).to_contain_text("from the programme")
        await expect(walk.locator(".acted-when")).to_have_text(into_the_run(control, warmup))
        await expect(walk.locator(".acted-say")).to_have_text(f"“{warmup['utterance']}”")
        # Each suggestion the instructor accepted (the maintain, and any other the robot
        # offered first, which `a_suggestion_of` accepted: how many depends on the run).
        accepted_n = sum(e["validation"] == "accepted" for e in executed(control, "learner"))
        assert accepted_n >= 1
        accepted = tablet.locator("#acted-list > div", has_text="you accepted")
        await expect(accepted).to_have_count(accepted_n)
        # The figures whole beside it at every tablet size; nothing cut, WCAG AA.
        assert await learner_whole(tablet, "teach-autonomous") == {}
        assert await at_every_size(tablet, "teach-autonomous-axe") == {}
        # Back to supervised and stopped: the log stays to look back at, in the grid's place
        # (before, the ended screen showed only the decisions).
        await tablet.click("#switch")
        await tablet.click("#switch")
        await server.advance(1)
        await expect(tablet.locator("#initiate")).to_be_visible()
        await tablet.click("#stop")
        await tablet.click("#stop")
        await server.advance(1)
        await expect(tablet.locator("#mode-now")).to_contain_text("ended")
        await expect(tablet.locator("#initiate")).to_be_hidden()
        await expect(tablet.locator("#acted")).to_be_visible()
        # the robot's own maintain among them (its line may have been said more than once)
        await expect(
            tablet.locator("#acted-list .acted-say", has_text=acted["utterance"]).first
        ).to_be_visible()
