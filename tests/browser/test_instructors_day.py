"""Issue 33: an instructor's day on the tablet, in Chromium, two runners, ten simulated minutes.

The tablet shows Maya at 1024x600 and answers her suggestions; Chris's wait on his tab. The
learner is the paper's adapted KNN (`classifier="knn"`): one exemplar of "time, positive" makes
it suggest that in both sessions whenever the moderator lets it (the learner is shared). Asserted
throughout: no learner suggestion of a session not on screen ran by timeout (item 1), the pending
card is in the viewport whenever one is pending (item 3), and every control of the live panel is
on the 1024x600 screen without scrolling (item 3). On the way: Chris's tab shows his waiting
suggestion with its seconds and chimes (item 1), a grid tap answers the suggestion of the same
action (item 4), and the learner's figures never cover Accept, Refuse or Not now (item 5).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from typing import Any

import pytest
from playwright.async_api import Page, expect

from tests.browser.chromium import SHOTS
from tests.browser.conftest import signed_in_tablet

pytestmark = [pytest.mark.browser, pytest.mark.slow]

DAY_S = 600.0  # ten simulated minutes
STEP_S = 2.0  # the tablet is looked at every two simulated seconds (a suggestion waits 6)
SEEN_S = 2.0  # app/moderation/screens.py: a suggestion is seen after two seconds on screen

# Where the page is now: what an instructor holding it could see and reach. `controls`: the live
# panel's buttons and toggles that are shown, and those not wholly on the screen.
LOOK = """() => {
  const on = (r) => r.top >= 0 && r.left >= 0
    && r.bottom <= innerHeight + 0.5 && r.right <= innerWidth + 0.5;
  const card = document.getElementById('card-body');
  const pending = card.offsetParent !== null;
  const shown = [...document.querySelectorAll('#main button, #main summary')]
    .filter((b) => b.offsetParent);
  return {
    pending,
    cardInView: pending && on(document.getElementById('card').getBoundingClientRect()),
    offScreen: shown.filter((b) => !on(b.getBoundingClientRect()))
      .map((b) => b.id || b.textContent.trim()),
    controls: shown.length,
    scrolls: document.documentElement.scrollHeight > innerHeight,
    what: pending ? document.getElementById('card-what').textContent : null,
    chris: [...document.querySelectorAll('#tabs button.waiting')]
      .find((b) => b.textContent.includes('Chris'))?.querySelector('.tab-wait').textContent ?? null,
  };
}"""
# Whether the card's answers are each the topmost thing at their centre: nothing covers them.
UNCOVERED = """() => ['accept', 'refuse', 'notnow'].map((id) => {
  const b = document.getElementById(id);
  const r = b.getBoundingClientRect();
  const top = document.elementFromPoint(r.left + r.width / 2, r.top + r.height / 2);
  return b.contains(top);
})"""


def learner_decisions(events: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    return {
        e["event"]["id"]: e["event"]
        for e in events
        if e["event"]["type"] == "decision" and e["event"]["origin"] == "learner"
    }


async def show(tablet: Page, name: str) -> None:
    await tablet.locator("#tabs button", has_text=name).click()
    await expect(tablet.locator("#who")).to_have_text(name)


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_an_instructors_day_with_two_runners(database_url: str) -> None:
    runners = [("T01", "Maya"), ("T02", "Chris")]
    # Count the buzzes (a headless page has no motor, and no speaker to listen to).
    buzzes = "window.buzzes = 0; navigator.vibrate = () => ++window.buzzes;"
    async with signed_in_tablet(
        database_url, runners, viewport=(1024, 600), init_script=buzzes
    ) as gym:
        server, token, tablet = gym.server, gym.token, gym.tablet
        maya, chris = gym.people["Maya"], gym.people["Chris"]
        async with server.client(token=token) as control:
            ids = {}
            for name, pid in (("Maya", maya), ("Chris", chris)):
                ids[name] = (await control.call("session.start", participant_id=pid))["session_id"]
                await control.call("session.subscribe", session_id=ids[name])
            await server.advance(1)
            await show(tablet, "Maya")
            await tablet.click("#accept")  # Maya's warm-up walk, in its style
            await server.advance(3)
            # Chris's warm-up walk: nobody saw it, and the programme keeps time: it ran, untaught.
            await server.advance(4)
            chris_walk = [
                e["event"]
                for e in control.events
                if e["event"]["type"] == "decision" and e["event"]["session_id"] == ids["Chris"]
            ]
            assert [(d["outcome"], d["trained"]) for d in chris_walk] == [("unseen", False)]
            await tablet.click('[data-action="time/positive"]')  # one exemplar: both suggest it

            shown_when: dict[str, int] = {}  # learner decision id -> the session on screen then
            chimed_for_chris = False
            # A refusal or a "not now" silences "time" near that state (Algorithm 3: the closest
            # instance's reward), so the instructor shows it again now and then, as one would.
            answers: Iterator[str] = iter(
                ["accept", "grid", "figures", "notnow", "accept", "refuse"] * 40
            )
            figures_opened = 0
            shown_again = server.clock.now()
            looked = 0
            begin = server.clock.now()
            current = ids["Maya"]
            while server.clock.now() < begin + DAY_S:
                # Minutes 5 to 6 on Chris's tab (his suggestions now seen, left to pass), then back.
                minute = (server.clock.now() - begin) / 60
                wanted = ids["Chris"] if 5 <= minute < 6 else ids["Maya"]
                if wanted != current:
                    await show(tablet, "Chris" if wanted == ids["Chris"] else "Maya")
                    current = wanted
                    if current == ids["Chris"]:  # shows his robot the time left, then waits
                        await tablet.click('[data-action="time/positive"]')
                await server.advance(STEP_S)
                for d in learner_decisions(control.events):
                    shown_when.setdefault(d, current)
                seen = await tablet.evaluate(LOOK)
                looked += 1
                assert seen["offScreen"] == [], (server.clock.now(), seen)
                assert not seen["scrolls"], server.clock.now()
                assert seen["controls"] >= 18  # the grid's 15, mode, Stop, Undo (and the card's)
                if seen["pending"]:
                    assert seen["cardInView"], server.clock.now()
                if current == ids["Maya"] and seen["chris"] is not None:
                    # His tab says a suggestion waits, and for how long; it chimed.
                    assert seen["chris"].startswith("suggestion · "), seen
                    if not chimed_for_chris:
                        await tablet.screenshot(path=SHOTS / "teach-day-chris-waits-1024x600.png")
                    chimed_for_chris = (
                        chimed_for_chris or await tablet.evaluate("window.buzzes") > 0
                    )
                if current != ids["Maya"]:
                    continue
                if not seen["pending"]:
                    if server.clock.now() - shown_again >= 40:
                        await tablet.click('[data-action="time/positive"]')
                        shown_again = server.clock.now()
                    continue
                if "walk" in seen["what"] or "run" in seen["what"]:
                    await tablet.click("#accept")  # a run or walk: its style is fine
                    continue
                how = next(answers)
                if how == "figures":
                    # The learner's figures open in the card's flow: the answers stay uncovered.
                    # (Its line may not be drawn yet, or any more: the card is repainted as the
                    # suggestion comes and goes; then the next suggestion is looked at.)
                    summary = tablet.locator("#card-numbers summary")
                    try:
                        await expect(summary).to_be_visible(timeout=5000)
                    except AssertionError:
                        answers = itertools.chain(["figures"], answers)
                        continue
                    await summary.click()
                    figures_opened += 1
                    await expect(tablet.locator("#card-numbers-text")).to_be_visible()
                    assert await tablet.evaluate(UNCOVERED) == [True, True, True]
                    assert (await tablet.evaluate(LOOK))["offScreen"] == []
                    await tablet.click("#accept")
                elif how == "grid":
                    # Tapping the suggested action on the grid answers the suggestion: accepted.
                    before = len(learner_decisions(control.events))
                    await tablet.click('[data-action="time/positive"]')
                    await control.wait(lambda n=before: len(learner_decisions(control.events)) > n)
                    newest = list(learner_decisions(control.events).values())[-1]
                    assert newest["outcome"] == "accepted", newest
                else:
                    await tablet.click(f"#{how}")
            await tablet.screenshot(path=SHOTS / "teach-day-1024x600.png")

        decided = learner_decisions(control.events)
        outcomes: dict[tuple[int, int], list[str]] = {}  # (session, session on screen) -> outcomes
        for d_id, d in decided.items():
            outcomes.setdefault((d["session_id"], shown_when[d_id]), []).append(d["outcome"])
        maya_id, chris_id = ids["Maya"], ids["Chris"]
        # Chris waited, but for his minute on screen: unseen, every one, none ran by timeout.
        # (or withdrawn when his run or walk fell due, as any pending suggestion is)
        assert set(outcomes[(chris_id, maya_id)]) <= {"unseen", "withdrawn"}, outcomes
        assert outcomes[(chris_id, maya_id)].count("unseen") >= 10, outcomes
        # On screen for that minute, his were seen, and passed by timeout as in the paper.
        assert "passive_accepted" in outcomes.get((chris_id, chris_id), []), outcomes
        # Maya's were answered on her tab, by every means; while Chris was shown, hers waited.
        assert {"accepted", "refused", "not_now"} <= set(outcomes[(maya_id, maya_id)])
        assert "unseen" not in outcomes[(maya_id, maya_id)], outcomes
        assert "passive_accepted" not in outcomes.get((maya_id, chris_id), []), outcomes
        # No learner suggestion ran by timeout in a session not on screen.
        for d_id, d in decided.items():
            if d["outcome"] == "passive_accepted":
                assert shown_when[d_id] == d["session_id"], d
        assert chimed_for_chris
        assert figures_opened >= 1  # the figures were opened over a suggestion, answers clear
        assert looked >= DAY_S / STEP_S - 20
