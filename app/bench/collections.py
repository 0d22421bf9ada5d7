"""The server's garbage collections in a bench's run, from its /metrics (issue 35)."""

from __future__ import annotations

import httpx

GENERATIONS = ("young", "middle", "full")


async def collections(urls: list[str], token: str | None) -> dict[str, float] | None:
    """The garbage collector's figures from each server's /metrics, summed (longest: the
    most), or None without a token (servers this bench did not start)."""
    if token is None:
        return None
    figures: dict[str, float] = {}
    async with httpx.AsyncClient(timeout=10) as http:
        for url in urls:
            shown = await http.get(f"{url}/metrics", headers={"Authorization": f"Bearer {token}"})
            shown.raise_for_status()
            for line in shown.text.splitlines():
                if not line.startswith("insitu_gc_"):
                    continue
                name, value = line.rsplit(" ", 1)
                longest = name.startswith("insitu_gc_pause_seconds_max")
                figures[name] = (
                    max(figures.get(name, 0.0), float(value))
                    if longest
                    else (figures.get(name, 0.0) + float(value))
                )
    return figures


def collected(
    before: dict[str, float] | None, after: dict[str, float] | None
) -> dict[str, dict[str, float]] | None:
    if before is None or after is None:
        return None

    def of(family: str, g: int) -> tuple[float, float]:
        name = f'insitu_gc_{family}{{generation="{g}"}}'
        return before.get(name, 0.0), after.get(name, 0.0)

    report = {}
    for g, generation in enumerate(GENERATIONS):
        count, seconds, longest = (
            of("collections_total", g),
            of("pause_seconds_total", g),
            of("pause_seconds_max", g),
        )
        report[generation] = {
            "count": round(count[1] - count[0]),
            "ms": round((seconds[1] - seconds[0]) * 1e3, 1),
            "longest_ms": round(longest[1] * 1e3, 2),
        }
    return report
