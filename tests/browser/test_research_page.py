"""The researcher's page in Chromium: figures from the log, a test, curves, replay, a download."""

from __future__ import annotations

import pytest
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from tests.browser.axe import at_every_size
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.browser.test_pages import local_only
from tests.conftest import STAFF
from tests.research.test_figures import log_session
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

pytestmark = pytest.mark.browser


async def log_other_scenarios(server, first: int, second: int, token: str) -> None:
    """A finished nonogram session and a companion session with a survey, straight into the log."""
    from datetime import UTC, datetime

    import httpx
    from sqlalchemy import insert

    from app.scenarios.companion.catalogue import ACTIVITIES
    from app.sessions.models import Session, SessionEvent

    at = datetime(2026, 1, 6, tzinfo=UTC)
    async with server.app.state.sessionmaker() as db, db.begin():
        tutor = Session(
            participant_id=first,
            scenario="nonogram",
            condition="personalised",
            status="completed",
            started_at=at,
            summary={
                "pre_s": 60.0,
                "post_s": 47.5,
                "improvement_s": 12.5,
                "rounds": 9,
                "policy": "thompson",
                "probabilities": [0.3, 0.25, 0.25, 0.2],
                "puzzles": [{"phase": "interaction", "seconds": 70.0}],
            },
        )
        companion = Session(
            participant_id=second,
            scenario="companion",
            condition="explicit",
            status="completed",
            started_at=at,
            summary={"seconds": 1250.0},
        )
        db.add_all([tutor, companion])
        await db.flush()
        updates = [("animals", 5.0), ("noise", 0.0), ("cooking", 4.0), ("sad", 1.0)]
        await db.execute(
            insert(SessionEvent),
            [
                {
                    "session_id": companion.id,
                    "seq": n,
                    "at": at,
                    "type": "q_updated",
                    "payload": {"activity": a, "reward": r},
                }
                for n, (a, r) in enumerate(updates, start=1)
            ],
        )
    survey = {a.name: 3 for a in ACTIVITIES} | {"animals": 5, "noise": 0, "sad": 1, "cooking": 4}
    async with httpx.AsyncClient(base_url=server.url) as http:
        answer = await http.put(
            f"/api/participants/{second}/survey",
            json={"ratings": survey},
            headers={"Authorization": f"Bearer {token}"},
        )
        assert answer.status_code == 204


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_research_page(database_url: str) -> None:
    async with running_server(database_url) as server, async_playwright() as playwright:
        instructor = await server.token(Role.INSTRUCTOR)
        first = await make_participant(server, instructor)
        second = await make_participant(server, instructor, code="T02", display_name="Kim")
        for n in range(3):
            await log_session(
                server,
                participant_id=first,
                condition="supervised",
                actions=[("time", "positive")] * (3 + n) + [("social", "challenging")] * 2,
                decisions=[("accepted", "learner")] * (2 + n)
                + [("refused", "learner"), ("not_now", "learner")],
                minutes=10,
                threshold=0.8 + 0.03 * n,
            )
        await log_session(
            server,
            participant_id=second,
            condition="autonomous",
            actions=[("social", "sympathetic")] * 5
            + [("check_user", "sympathetic"), ("reward", "positive"), ("reward", "positive")],
            decisions=[("autonomous", "learner")] * 8,
            minutes=12,
            threshold=0.9,
        )
        async with server.client(token=instructor) as tablet:  # a live session: instances to replay
            sid = (await tablet.call("session.start", participant_id=second))["session_id"]
            for action in (("time", "positive"), ("reward", "positive"), ("time", "positive")):
                await server.advance(12)
                await tablet.call(
                    "action.initiate", session_id=sid, action_type=action[0], style=action[1]
                )
            await tablet.call("session.stop", session_id=sid)

        await log_other_scenarios(server, first, second, instructor)
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = await browser.new_page(
            viewport={"width": 1280, "height": 800}, accept_downloads=True
        )
        outside: list[str] = []
        local_only(page, server.url, outside)
        SHOTS.mkdir(exist_ok=True)
        await page.goto(f"{server.url}/research")
        assert await at_every_size(page, "research-sign-in") == {}
        # An instructor is told why the page stays shut, not dropped back silently (item 15).
        email, password = STAFF[Role.INSTRUCTOR]
        await page.get_by_label("Email").fill(email)
        await page.get_by_label("Password").fill(password)
        await page.click("#login button")
        await expect(page.locator("#login-error")).to_have_text(
            "This page is for researchers and admins: that account cannot see it."
            " Sign in with a researcher account."
        )
        await expect(page.locator("#login")).to_be_visible()
        email, password = STAFF[Role.RESEARCHER]
        await page.fill("#email", email)
        await page.fill("#password", password)
        await page.click("#login button")
        await expect(page.locator("#dist-chart .u-title")).to_have_text(
            "Normalised action distributions by condition"
        )
        await expect(page.locator("#dist-chart .u-legend")).to_contain_text(
            "autonomous (8 actions)"
        )
        # The canvas's figures in the page too: its title, its axes' and the actions in words
        # (item 16). autonomous: T02's 8 actions, 1 a check-in: 1/8 = 0.125 of them.
        words = page.locator("#dist-chart-words")
        await words.locator("summary").click()
        await expect(words.locator("caption")).to_have_text(
            "Normalised action distributions by condition Across: action. Up: share of actions."
        )
        check_in = words.locator("tr", has_text="Check in (sympathetic)")
        await expect(check_in.locator("td")).to_have_text(["Check in (sympathetic)", "0.125", "0"])
        await expect(words).not_to_contain_text("check_user")
        await expect(words.locator("thead th").nth(0)).to_have_text("action")
        await expect(words.locator("thead th").nth(1)).to_have_text("autonomous (8 actions)")
        # Who is signed in, and a way out (issue 33, item 17).
        await expect(page.locator("#whoami")).to_have_text(
            f"Signed in as {STAFF[Role.RESEARCHER][0]} (researcher)"
        )
        await expect(page.locator("#signout")).to_be_visible()
        assert await at_every_size(page, "research-distributions") == {}

        await page.click('nav [data-view="compare"]')
        # The same group twice is refused (item 17).
        await page.select_option("#cmp-a", "T01")
        await page.select_option("#cmp-b", "T01")
        await expect(page.locator("#cmp-go")).to_be_disabled()
        await expect(page.locator("#cmp-note")).to_have_text(
            "Pick two different groups to compare."
        )
        await page.select_option("#cmp-b", "T02")
        await page.click("#cmp-go")
        await expect(page.locator("#cmp-result")).to_contain_text("differ (p < 0.01)")
        await expect(page.locator("#cmp-result")).to_contain_text("Fisher-Freeman-Halton")
        # Fewer than 30 actions a group: said beside the p-value (item 17).
        await expect(page.locator("#cmp-result .warning")).to_contain_text("Too few actions")
        # Actions as a reader says them, not identifiers (item 16).
        await expect(page.locator("#cmp-table")).not_to_contain_text("check_user")
        assert await at_every_size(page, "research-compare") == {}

        await page.click('nav [data-view="curves"]')
        # One person at a time: nobody's sessions are joined to another's (item 16).
        options = await page.locator("#curve-who option").all_text_contents()
        assert options == ["T01", "T02"]
        await page.select_option("#curve-who", "T02")
        await page.select_option("#curve-who", "T01")
        for chart, title in (
            ("curve-rate", "How often the learner suggested: T01"),
            ("curve-acceptance", "How many of them the instructor accepted: T01"),
            ("curve-thresholds", "confidence thresholds after each session: T01"),
            ("curve-answers", "answers to the learner, and their own exemplars: T01"),
        ):
            await expect(page.locator(f"#{chart} .u-title")).to_contain_text(title)
            # one y axis a chart: uPlot draws an axis per scale, the x and one y
            assert await page.locator(f"#{chart} .u-axis").count() == 2
        # The curves in words: titled axes with units, T01's three sessions and nobody else's.
        # Session n (0-2) logged 4 + n learner suggestions in 10 min, 2 + n of them accepted.
        rate = page.locator("#curve-rate-words")
        await rate.locator("summary").click()
        await expect(rate.locator("caption")).to_have_text(
            "How often the learner suggested: T01"
            " Across: T01's sessions, in order. Up: suggestions per minute."
        )
        await expect(rate.locator("tbody tr")).to_have_count(3)
        await expect(rate.locator("tbody td:nth-child(2)")).to_have_text(["0.4", "0.5", "0.6"])
        accepted = page.locator("#curve-acceptance-words")
        await expect(accepted.locator("caption")).to_contain_text("Up: accepted (% answered).")
        # 2/4, 3/5, 4/6 as the axis says them
        await expect(accepted.locator("tbody td:nth-child(2)")).to_have_text(
            ["50 %", "60 %", "67 %"]
        )
        await expect(page.locator("#curve-thresholds-words thead th")).to_have_text(
            ["T01's sessions, in order", "style learner", "action learner"]
        )
        await expect(page.locator("#curve-answers-words thead th")).to_contain_text(
            ["timed out, ran"]
        )
        await accepted.locator("summary").click()
        assert await at_every_size(page, "research-curves") == {}
        await page.select_option("#curve-who", "T02")
        await expect(rate.locator("caption")).to_contain_text("suggested: T02")
        await expect(rate.locator("tbody tr")).to_have_count(2)  # T02: a logged and a live session

        await page.click('nav [data-view="replay"]')
        await page.check("#rp-face")
        await page.click("#rp-go")
        await expect(page.locator("#rp-result")).to_contain_text(
            "KNN without lip_pull, mouth_open agrees"
        )
        await page.screenshot(path=SHOTS / "research-replay-1280x800.png")

        await page.click('nav [data-view="tutor"]')
        await expect(page.locator("#tutor-table")).to_contain_text("personalised")
        await expect(page.locator("#tutor-table")).to_contain_text("12.5")  # 60.0 - 47.5
        # Each person's current probabilities per category, and the policy behind them.
        await expect(page.locator("#tutor-table")).to_contain_text("thompson")
        await expect(page.locator("#tutor-table")).to_contain_text("p(information)")
        await expect(page.locator("#tutor-table")).to_contain_text("30 %")
        await page.screenshot(path=SHOTS / "research-tutor-1280x800.png")
        await page.click('nav [data-view="companion"]')
        await expect(page.locator("#companion-table")).to_contain_text("explicit")
        await expect(page.locator("#companion-table")).to_contain_text("pooled (paper 002)")
        await page.screenshot(path=SHOTS / "research-companion-1280x800.png")

        await page.click('nav [data-view="exports"]')
        async with page.expect_download() as waiting:
            await page.click('[data-download="/api/export/bundle"]')
        download = await waiting.value
        assert download.suggested_filename.startswith("insitu-bundle-")
        # Signing out leaves the page shut (issue 33, item 17).
        await page.click("#signout")
        await expect(page.locator("#login")).to_be_visible()
        await expect(page.locator("#app")).to_be_hidden()
        assert await page.evaluate("sessionStorage.getItem('research-token')") is None
        await browser.close()
        assert outside == []
