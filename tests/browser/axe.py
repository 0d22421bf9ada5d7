"""axe-core (vendored in frontend/vendor/axe/) run inside a page: WCAG 2.2 AA, serious or worse.

The page loads it from this server's own /static, so its Content-Security-Policy allows it.
"""

from __future__ import annotations

from playwright.async_api import Page

from tests.browser.chromium import SHOTS

AXE_URL = "/static/vendor/axe/axe.min.js"
TAGS = ["wcag2a", "wcag2aa", "wcag21a", "wcag21aa", "wcag22aa"]
RUN = """async (tags) => {
  const only = { type: "tag", values: tags };
  const found = await axe.run(document, { runOnly: only, resultTypes: ["violations"] });
  const where = (v) => v.nodes.slice(0, 4).map((n) => n.target.join(" ")).join(", ");
  const why = (v) => v.nodes[0]?.failureSummary?.split("\\n").slice(1, 2).join("") ?? "";
  return found.violations
    .filter((v) => v.impact === "serious" || v.impact === "critical")
    .map((v) => `${v.id} (${v.impact}): ${where(v)} ${why(v)}`);
}"""


async def serious_violations(page: Page) -> list[str]:
    """Each serious or critical WCAG violation on the page as it is now, with its first nodes."""
    if not await page.evaluate("typeof axe !== 'undefined'"):
        await page.add_script_tag(url=AXE_URL)
    found: list[str] = await page.evaluate(RUN, TAGS)
    return found


SIZES = {"1280x800": (1280, 800), "1024x600": (1024, 600), "390x844": (390, 844)}
# Buttons whose words do not fit in them: axe does not see a label cut off by its box ("as
# sympathet" on the tablet's card at 1280 px, "Sto" on the companion's kiosk at 390 px).
CUT_OFF = """() => [...document.querySelectorAll('button')]
  .filter((b) => b.offsetParent && (b.scrollWidth > b.clientWidth + 0.5
    || b.scrollHeight > b.clientHeight + 0.5))
  .map((b) => `${b.id ? '#' + b.id : b.textContent.trim().slice(0, 30)}`)"""


async def at_every_size(page: Page, shot: str) -> dict[str, list[str]]:
    """Screenshot the page as it is at each size (tests/artifacts/<shot>-<size>.png); axe's
    serious findings, any width past the screen's, and any button whose words are cut off,
    per size that has one."""
    found: dict[str, list[str]] = {}
    for name, (width, height) in SIZES.items():
        await page.set_viewport_size({"width": width, "height": height})
        await page.wait_for_timeout(100)  # the layout settles
        await page.screenshot(path=SHOTS / f"{shot}-{name}.png")
        found[name] = await serious_violations(page)
        overflow = await page.evaluate("document.documentElement.scrollWidth - innerWidth")
        if overflow > 0:
            found[name].append(f"the page is {overflow} px wider than the {width} px screen")
        found[name] += [f"cut off: {button}" for button in await page.evaluate(CUT_OFF)]
    await page.set_viewport_size({"width": 1280, "height": 800})
    return {k: v for k, v in found.items() if v}
