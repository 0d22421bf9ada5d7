"""axe-core (vendored in frontend/vendor/axe/) run inside a page: WCAG 2.2 AA, serious or worse.

The page loads it from this server's own /static, so its Content-Security-Policy allows it.
"""

from __future__ import annotations

from playwright.async_api import Page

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
