"""Utterance dictionaries: one file per {action, style} pairing in `dialogues/`.

`dialogues/<action>.<style>.txt` holds one utterance per line (`#` starts a comment). An
utterance may use {name}, {duration} (the next segment's length, for run and walk) and
{remaining} (what is left of the current segment, for time) with {part} (that segment: "warm-up",
"walk", "run" or "cool-down").
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from app.settings import ROOT

DIALOGUES = ROOT / "dialogues"


@dataclass(frozen=True, slots=True)
class Utterance:
    text: str
    index: int


def _count(n: int, unit: str) -> str:
    return f"{n} {unit}" if n == 1 else f"{n} {unit}s"  # "1 second", not "1 seconds"


def spoken_duration(seconds: float) -> str:
    """Seconds as the robot says them: "5 minutes", "a minute and a half", "90 seconds"."""
    seconds = round(seconds)
    if seconds < 60:
        return _count(seconds, "second")
    minutes, rest = divmod(seconds, 60)
    if rest == 30:
        return "a minute and a half" if minutes == 1 else f"{minutes} and a half minutes"
    if rest:
        return (
            f"{minutes} minutes and {_count(rest, 'second')}"
            if minutes > 1
            else f"a minute and {_count(rest, 'second')}"
        )
    return _count(minutes, "minute")


# The segment as the robot names it in a time line: "only 3 minutes of this warm-up to go" (issue
# 33, item 13: "only 3 minutes and 36 seconds to go!" in the warm-up read as the whole run).
PART = {"warmup": "warm-up", "walk": "walk", "run": "run", "cooldown": "cool-down"}


class Dialogues:
    def __init__(self, folder: Path = DIALOGUES) -> None:
        self._lines: dict[tuple[str, str], list[str]] = {}
        for path in sorted(folder.glob("*.txt")):
            action, _, style = path.stem.partition(".")
            lines = [
                line.strip()
                for line in path.read_text().splitlines()
                if line.strip() and not line.lstrip().startswith("#")
            ]
            self._lines[(action, style)] = lines

    def pairings(self) -> list[tuple[str, str]]:
        return sorted(self._lines)

    def lines(self, action: str, style: str) -> list[str]:
        try:
            return self._lines[(action, style)]
        except KeyError:
            raise KeyError(f"no dialogue file dialogues/{action}.{style}.txt") from None

    def next(
        self,
        action: str,
        style: str,
        *,
        last_index: int | None,
        avoid: str | None = None,
        **values: str,
    ) -> Utterance:
        """The entry after the one this participant heard last, wrapping round at the end, and
        never `avoid` (the last line this person was offered or told, from any dialogue: the
        same words twice in a row, issue 32), while the file has another."""
        lines = self.lines(action, style)
        index = 0 if last_index is None else (last_index + 1) % len(lines)
        for step in range(len(lines)):
            at = (index + step) % len(lines)
            text = lines[at].format(**values)
            if text != avoid:
                return Utterance(text, at)
        return Utterance(lines[index].format(**values), index)
