"""Issue 23, item 2, on the instructor's tablet: the robot does not nag.

A live C25K session in Chromium on the simulated clock (tests/sessions/live.py), the tablet
watched every half second of it. The learner is the paper's adapted KNN (`classifier="knn"`):
one exemplar with a reward of +1 makes it suggest that label whenever the moderator lets it
(similarity near 1 > the 0.8 threshold), and a passive acceptance (0) silences the label again,
so what the card shows is the moderator's rules and nothing else. The rules (SessionSettings):
no learner check-in for 120 s after one ran; each timed-out suggestion in a row doubles the 10 s
gap before the next (20, 40, 80 s). Before them the check-in came back on the next 10 s slot.
"""

from __future__ import annotations

import itertools

import pytest
from playwright.async_api import Page, expect

from tests.browser.axe import at_every_size
from tests.browser.conftest import signed_in_tablet
from tests.sessions.live import Server

pytestmark = pytest.mark.browser

TICK_S = 0.5  # the harness moves the clock a 2 Hz tick at a time
# The card is looked at after each tick and paints a suggestion up to a few ticks after the server
# made it (the socket, then the paint): the times below are good to this.
SLACK_S = 2.0
REST_S = 120.0  # SessionSettings.check_in_rest_s
GAP_S = 10.0  # SessionSettings.min_interval_s
TIMEOUT_S = 6.0  # SessionSettings.timeout_s


async def initiate(tablet: Page, server: Server, action: str) -> float:
    """Tap an initiate button; the simulated time it ran."""
    initiated = tablet.locator("#history div", has_text="initiated")
    before = await initiated.count()
    await tablet.click(f'[data-action="{action}"]')
    await expect(initiated).to_have_count(before + 1)  # the server took it: the time is now
    at = server.clock.now()
    await server.advance(1)
    return at


async def watch(tablet: Page, server: Server, until: float) -> list[tuple[float, str]]:
    """Each suggestion the card showed from now until the simulated time `until`: (when, what)."""
    shown: list[tuple[float, str]] = []
    last = ""
    while server.clock.now() + TICK_S <= until:
        await server.advance(TICK_S)
        now = ""
        if await tablet.locator("#card-body").is_visible():
            now = await tablet.locator("#card-what").inner_text()
        if now and now != last:
            shown.append((server.clock.now(), now))
        last = now
    return shown


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_card_rests_a_check_in_and_backs_off_unanswered(database_url: str) -> None:
    async with signed_in_tablet(database_url, [("T01", "Jo")]) as gym:
        server, token, tablet, jo = gym.server, gym.token, gym.tablet, gym.people["Jo"]
        async with server.client(token=token) as control:
            await control.call("session.start", participant_id=jo)
        await server.advance(1)
        await tablet.click("#accept")  # the warm-up's style
        await server.advance(1)

        # The instructor asks how Jo feels, and shows the robot the time left once.
        asked = await initiate(tablet, server, "check_user/sympathetic")
        await initiate(tablet, server, "time/positive")
        first = await watch(tablet, server, asked + REST_S - TICK_S)
        # The time left came (and timed out, unanswered); the check-in did not, all 120 s,
        # though the learner holds it at +1 and the 20 s gap after one timeout had room.
        assert [what for _, what in first] == ["time · positive"]
        assert first[0][0] - asked <= GAP_S + SLACK_S
        await expect(tablet.locator("#history")).to_contain_text("let pass · time")
        # Two minutes in, one timeout answered by nobody: readiness says so in words.
        readiness = tablet.locator("#readiness")
        await expect(readiness).to_contain_text("accepted, of its last suggestion")
        await expect(readiness).to_contain_text("your actions a minute (the last 2 minutes)")
        assert await at_every_size(tablet, "teach-check-in-rests") == {}
        # ... and once the two minutes are up it is suggested again: the rest is what held it.
        later = await watch(tablet, server, server.clock.now() + 10)
        assert [what for _, what in later] == ["check PRE · sympathetic"]
        assert asked + REST_S <= later[0][0] <= asked + REST_S + SLACK_S

        # Three exemplars, then nobody answers: each gap is twice the one before (20, 40 s).
        await server.advance(TIMEOUT_S)  # the check-in times out and runs (it rests again)
        for action in ("time/positive", "performance/challenging", "get_closer/neutral"):
            await initiate(tablet, server, action)  # an exemplar: the gap is 10 s again
        unanswered = await watch(
            tablet, server, server.clock.now() + GAP_S + 2 * GAP_S + 4 * GAP_S + 4
        )
        assert len(unanswered) == 3, unanswered
        times = [at for at, _ in unanswered]
        gaps = [b - a for a, b in itertools.pairwise(times)]
        assert gaps[0] == pytest.approx(2 * GAP_S, abs=SLACK_S)  # after one timeout
        assert gaps[1] == pytest.approx(4 * GAP_S, abs=SLACK_S)  # after two in a row
        await expect(tablet.locator("#history")).to_contain_text("let pass")
        assert not any("check PRE" in what for _, what in unanswered)
