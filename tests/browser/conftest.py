"""The instructor's tablet in Chromium beside a live server on the simulated clock, with its
runners enrolled: the setup the tablet's walk-throughs share."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import dataclass
from typing import Any

from playwright.async_api import Page, async_playwright

from app.auth.models import Role
from app.settings import SessionSettings
from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.browser.test_pages import local_only
from tests.browser.test_teach_screens import sign_in
from tests.sessions.live import Server, running_server
from tests.sessions.test_session_protocol import make_participant


@dataclass
class Gym:
    server: Server
    token: str  # the instructor's
    people: dict[str, int]  # display name -> participant id
    tablet: Page


@asynccontextmanager
async def signed_in_tablet(
    database_url: str,
    runners: list[tuple[str, str]],
    *,
    viewport: tuple[int, int] = (1280, 800),
    init_script: str | None = None,
    **settings: Any,
) -> AsyncIterator[Gym]:
    """The server (the learner is the paper's adapted KNN, `classifier="knn"`, which offers an
    exemplar straight back), `runners` enrolled ((code, display name)), and the tablet signed in
    as the instructor. On the way out: the page asked for nothing but this server."""
    async with (
        running_server(
            database_url, session=SessionSettings(classifier="knn"), **settings
        ) as server,
        async_playwright() as playwright,
    ):
        token = await server.token(Role.INSTRUCTOR)
        people = {
            name: await make_participant(server, token, code=code, display_name=name)
            for code, name in runners
        }
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        width, height = viewport
        tablet = await browser.new_page(viewport={"width": width, "height": height})
        if init_script is not None:
            await tablet.add_init_script(init_script)
        outside: list[str] = []
        local_only(tablet, server.url, outside)
        SHOTS.mkdir(exist_ok=True)
        await sign_in(tablet, server.url)
        yield Gym(server, token, people, tablet)
        await browser.close()
        assert outside == []
