"""OpenFace's per-frame CSV: parse rows, and follow a file as OpenFace appends to it.

OpenFace writes headers with stray spaces (`frame, face_id, timestamp, confidence, success,
AU12_r, ...`); names are stripped before use. Each row becomes a face reading: AU12 (lip corner
puller), AU25 (lips part) and AU26 (jaw drop) intensities, with confidence and success.
"""

from __future__ import annotations

import asyncio
import csv
import io
from collections.abc import AsyncIterator, Iterable
from pathlib import Path
from typing import Any

NEEDED = ("timestamp", "confidence", "success", "AU12_r", "AU25_r", "AU26_r")


def header(line: str) -> list[str]:
    """Column names with OpenFace's stray spaces removed; raises if a needed one is missing."""
    names = [name.strip() for name in next(csv.reader([line]))]
    missing = [n for n in NEEDED if n not in names]
    if missing:
        raise ValueError(f"not an OpenFace AU file: no column {', '.join(missing)}")
    return names


def frame(names: list[str], line: str) -> dict[str, Any]:
    """One row as a face reading body (without `at`: the poster adds its own time)."""
    cells = [cell.strip() for cell in next(csv.reader([line]))]
    if len(cells) != len(names):
        raise ValueError(f"a row has {len(cells)} cells, the header {len(names)}")
    row = dict(zip(names, cells, strict=True))
    return {
        "kind": "face",
        "au12": float(row["AU12_r"]),
        "au25": float(row["AU25_r"]),
        "au26": float(row["AU26_r"]),
        "confidence": float(row["confidence"]),
        "success": row["success"] in ("1", "1.0", "true", "True"),
        "timestamp": float(row["timestamp"]),
    }


def frames(lines: Iterable[str]) -> list[dict[str, Any]]:
    """Every frame of a finished file."""
    it = iter(lines)
    names = header(next(it))
    return [frame(names, line) for line in it if line.strip()]


async def follow(
    path: Path, *, poll_s: float = 0.1, stop: asyncio.Event | None = None
) -> AsyncIterator[dict[str, Any]]:
    """Frames as OpenFace appends them; a half-written last line waits for its newline."""
    names: list[str] | None = None
    position = 0
    pending = ""
    while stop is None or not stop.is_set():
        chunk = await asyncio.to_thread(_read_from, path, position)
        position += len(chunk.encode())
        pending += chunk
        *complete, pending = pending.split("\n")
        for line in complete:
            if not line.strip():
                continue
            if names is None:
                names = header(line)
                continue
            yield frame(names, line)
        if not chunk:
            await asyncio.sleep(poll_s)


def _read_from(path: Path, position: int) -> str:
    if not path.exists():
        return ""
    with path.open("rb") as handle:
        handle.seek(position)
        return io.TextIOWrapper(io.BytesIO(handle.read()), encoding="utf-8").read()
