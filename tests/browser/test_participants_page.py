"""Issue 23, item 9, on a staff screen: each participant's picture, picked in the browser at
enrolment or later.

The tablet, with no live session, links to /participants; there the instructor changes Jo's
picture with radio buttons (the pictures with their names, 44 px targets and more, arrows to move
between them) and enrols Sam with a picture, and the kiosk's "Tap your picture" shows both."""

from __future__ import annotations

import httpx
import pytest
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from app.participants.icons import ICONS
from tests.browser.axe import at_every_size
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.browser.test_pages import local_only
from tests.browser.test_teach_screens import sign_in
from tests.conftest import STAFF
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant
from tests.test_participants import participant

pytestmark = pytest.mark.browser

TARGET_PX = 44  # WCAG 2.5.5
RECORD = [  # Table III's questionnaire scores, as the form labels them
    "Extroversion",
    "Agreeableness",
    "Conscientiousness",
    "Emotional stability",
    "Openness to experience",
    "Activity level",
    "Thinking it through, their own rating",
    "Thinking it through, the instructor's rating",
]


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_staff_pick_a_picture_the_kiosk_shows(database_url: str) -> None:
    async with running_server(database_url) as server, async_playwright() as playwright:
        token = await server.token(Role.INSTRUCTOR)
        jo = await make_participant(server, token, code="T01", display_name="Jo", icon="otter")
        await make_participant(server, token, code="T02", display_name="Kim", icon="owl")
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        staff = await browser.new_page(viewport={"width": 1280, "height": 800})
        kiosk = await browser.new_page(viewport={"width": 1024, "height": 600})
        outside: list[str] = []
        for page in (staff, kiosk):
            local_only(page, server.url, outside)
        SHOTS.mkdir(exist_ok=True)

        await sign_in(staff, server.url)
        await expect(staff.locator("#empty")).to_be_visible()
        await staff.click("#people-link")  # from the empty tablet, signed in already
        await expect(staff).to_have_url(f"{server.url}/participants")
        jo_row = staff.locator(f'#list [data-participant="{jo}"]')
        await expect(jo_row).to_contain_text("Jo T01 · Otter")
        assert await at_every_size(staff, "participants-list") == {}

        await jo_row.get_by_role("button", name="Change Jo's picture").click()
        pictures = staff.get_by_role("group", name="Pick Jo's picture")
        radios = staff.get_by_role("radio")
        await expect(radios).to_have_count(len(ICONS))  # every picture the API allows
        await expect(staff.get_by_role("radio", name="Otter")).to_be_checked()  # hers now
        await expect(staff.get_by_role("radio", name="Otter")).to_be_focused()
        for label in await staff.locator("label.picture").all():
            box = await label.bounding_box()
            assert box and box["height"] >= TARGET_PX and box["width"] >= TARGET_PX
        loaded = await staff.evaluate(
            "[...document.querySelectorAll('label.picture img')].every((i) => i.naturalWidth > 0)"
        )
        assert loaded
        await expect(pictures).to_be_visible()
        # The keyboard alone: the arrows move between pictures (otter is last: on to fox), and
        # Tab then Enter saves.
        await staff.keyboard.press("ArrowRight")
        await expect(staff.get_by_role("radio", name="Fox")).to_be_checked()
        await staff.keyboard.press("ArrowRight")
        await expect(staff.get_by_role("radio", name="Owl")).to_be_checked()
        await staff.get_by_text("Penguin", exact=True).click()  # or a tap on the picture's name
        await expect(staff.get_by_role("radio", name="Penguin")).to_be_checked()
        assert await at_every_size(staff, "participants-picker") == {}
        await staff.keyboard.press("Tab")
        await expect(staff.get_by_role("button", name="Save the picture")).to_be_focused()
        await staff.keyboard.press("Enter")
        await expect(staff.locator("#saved")).to_have_text("Saved: Jo's picture is the penguin.")
        await expect(jo_row).to_contain_text("Jo T01 · Penguin")
        assert await at_every_size(staff, "participants-saved") == {}

        # Enrolling someone: the record with its labelled fields, and the picture picked there.
        await staff.click("#enrol")
        await expect(staff.locator("#edit-title")).to_have_text("Enrol a participant")
        await expect(staff.get_by_label("Code (pseudonymous, e.g. P07)")).to_be_focused()
        await staff.get_by_label("Code (pseudonymous, e.g. P07)").fill("T02")  # Kim's
        await staff.get_by_label("First name (staff and the robot say it)").fill("Sam")
        for score in RECORD:
            await staff.get_by_label(f"{score} (0 to 1)").fill("0.5")
        await staff.get_by_label("Resting heart rate (beats a minute)").fill("64")
        await staff.get_by_role("radio", name="Bee").check()
        assert await at_every_size(staff, "participants-enrol") == {}
        await staff.get_by_role("button", name="Enrol", exact=True).click()
        await expect(staff.locator("#saved")).to_have_text("Not saved: the code T02 is taken.")
        await staff.get_by_label("Code (pseudonymous, e.g. P07)").fill("T03")
        await staff.get_by_role("button", name="Enrol", exact=True).click()
        await expect(staff.locator("#saved")).to_have_text("Saved: Sam's picture is the bee.")
        await expect(staff.locator("#edit-title")).to_have_text("Sam's picture")
        await expect(staff.locator("#list li")).to_have_count(3)
        sam = staff.locator("#list li", has_text="Sam")
        await expect(sam).to_contain_text("Sam T03 · Bee")
        sam_id = int(await sam.get_attribute("data-participant") or 0)

        # The kiosk's "Tap your picture" shows Jo's new picture, and still not her name.
        await kiosk.goto(f"{server.url}/kiosk")
        jo_button = kiosk.locator(f'#people [data-participant="{jo}"]')
        await expect(jo_button.locator("img")).to_have_attribute(
            "src", "/static/vendor/twemoji/penguin.svg"
        )
        await expect(jo_button).to_have_text("J.")
        sam_button = kiosk.locator(f'#people [data-participant="{sam_id}"]')
        await expect(sam_button.locator("img")).to_have_attribute(
            "src", "/static/vendor/twemoji/bee.svg"
        )
        await kiosk.screenshot(path=SHOTS / "kiosk-pick-new-picture-1024x600.png")

        # A researcher sees the people and their pictures, and is told who changes them: no
        # Enrol, no Change buttons (they filled in a form the API then refused, issue 23).
        reader = await browser.new_page(viewport={"width": 1280, "height": 800})
        local_only(reader, server.url, outside)
        await reader.goto(f"{server.url}/participants")
        email, password = STAFF[Role.RESEARCHER]
        await reader.get_by_label("Email").fill(email)
        await reader.get_by_label("Password").fill(password)
        await reader.click("#login button")
        await expect(reader.locator("#list li")).to_have_count(3)
        await expect(reader.locator(f'#list [data-participant="{jo}"]')).to_contain_text(
            "Jo T01 · Penguin"
        )
        await expect(reader.locator("#read-only")).to_contain_text("An instructor or an admin")
        await expect(reader.locator("#enrol")).to_be_hidden()
        await expect(reader.get_by_role("button", name="Change Jo's picture")).to_have_count(0)
        assert await at_every_size(reader, "participants-researcher") == {}
        await browser.close()
        assert outside == []


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_enrolment_takes_not_known_and_keeps_kiosk_tiles_apart(database_url: str) -> None:
    """Issue 33, item 12: every score and the resting heart rate may be left "not known", each
    is explained in plain words, and a picture someone with the same initial has is not offered
    (the API refuses it too)."""
    async with running_server(database_url) as server, async_playwright() as playwright:
        token = await server.token(Role.INSTRUCTOR)
        await make_participant(server, token, code="T01", display_name="Jo", icon="otter")
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        staff = await browser.new_page(viewport={"width": 1280, "height": 800})
        outside: list[str] = []
        local_only(staff, server.url, outside)
        SHOTS.mkdir(exist_ok=True)
        await sign_in(staff, server.url)
        await expect(staff.locator("#empty")).to_be_visible()
        await staff.goto(f"{server.url}/participants")
        await staff.click("#enrol")
        await expect(staff.locator("#record-help")).to_contain_text(
            "Leave a box empty if it is not known"
        )
        for score in [*RECORD, "Resting heart rate (beats a minute)"]:
            box = staff.get_by_label(score if score.startswith("Resting") else f"{score} (0 to 1)")
            await expect(box).to_have_attribute("placeholder", "not known")
            described = await box.get_attribute("aria-describedby")
            assert described and await staff.locator(f"#{described}").text_content()
        await staff.get_by_label("Code (pseudonymous, e.g. P07)").fill("T05")
        await staff.get_by_label("First name (staff and the robot say it)").fill("Jules")
        # Jo has the otter: "J." with the otter would be Jo's tile on the kiosk.
        otter = staff.get_by_role("radio", name="Otter")
        await expect(otter).to_be_disabled()
        await expect(staff.locator('label.picture[data-icon="otter"]')).to_contain_text("Jo's")
        await staff.get_by_label("First name (staff and the robot say it)").fill("Sam")
        await expect(otter).to_be_enabled()  # "S." with the otter is another tile
        await staff.get_by_label("First name (staff and the robot say it)").fill("Jules")
        await staff.get_by_label("Extroversion (0 to 1)").fill("0.7")
        await staff.get_by_role("radio", name="Fox").check()
        await staff.locator('label.picture[data-icon="otter"]').scroll_into_view_if_needed()
        assert await at_every_size(staff, "participants-not-known") == {}
        await staff.get_by_role("button", name="Enrol", exact=True).click()
        await expect(staff.locator("#saved")).to_have_text("Saved: Jules's picture is the fox.")
        async with httpx.AsyncClient(base_url=server.url) as http:
            auth = {"Authorization": f"Bearer {token}"}
            listed = (await http.get("/api/participants", headers=auth)).json()
            jules = next(p for p in listed if p["code"] == "T05")
            assert jules["extroversion"] == 0.7
            assert jules["resting_heart_rate"] is None and jules["elaboration_self"] is None
            # Behind the form, the API refuses the tile too.
            again = await http.post(
                "/api/participants",
                json=participant(code="T06", display_name="Jan", icon="otter"),
                headers=auth,
            )
            assert again.status_code == 409
            assert "T01 already has the otter with the initial J" in again.json()["detail"]
        await browser.close()
        assert outside == []
