"""Issue 23, item 19: /docs and /redoc work offline (Swagger UI and ReDoc vendored), and there is
a /favicon.ico."""

from __future__ import annotations

import httpx
import pytest
from playwright.async_api import async_playwright, expect

from tests.browser.chromium import ARGS, CHROMIUM, SHOTS
from tests.browser.test_pages import local_only
from tests.sessions.live import running_server

pytestmark = pytest.mark.browser


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_api_docs_load_everything_from_this_server(database_url: str) -> None:
    async with running_server(database_url) as server, async_playwright() as playwright:
        async with httpx.AsyncClient(base_url=server.url) as http:
            icon = await http.get("/favicon.ico")
        assert icon.status_code == 200
        assert icon.headers["content-type"] == "image/x-icon"
        assert icon.content[:4] == b"\x00\x00\x01\x00"  # an ICO file's header
        browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = await browser.new_page(viewport={"width": 1280, "height": 800})
        outside: list[str] = []
        local_only(page, server.url, outside)
        failed: list[str] = []
        page.on("requestfailed", lambda r: failed.append(r.url))
        page.on("response", lambda r: failed.append(r.url) if r.status >= 400 else None)
        await page.goto(f"{server.url}/docs")
        await expect(page.locator(".swagger-ui .info .title")).to_contain_text("insitu")
        await expect(page.locator(".opblock-summary-path").first).to_be_visible()
        await page.screenshot(path=SHOTS / "docs-swagger-1280x800.png")
        assert outside == []  # nothing from a CDN: this is what made /docs blank offline
        assert failed == []
        errors: list[str] = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        await page.goto(f"{server.url}/redoc")
        await expect(page.locator("h1").first).to_contain_text("insitu")
        await expect(page.get_by_text("API docs by Redocly")).to_be_visible()
        await page.screenshot(path=SHOTS / "docs-redoc-1280x800.png")
        await browser.close()
        # ReDoc's bundle asked for its maker's logo from their CDN, a console error offline
        # (issue 33, item 17); the vendored bundle no longer draws it.
        assert outside == []
        assert failed == []
        assert errors == []
