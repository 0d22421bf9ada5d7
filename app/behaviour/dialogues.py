"""Utterance dictionaries: one file per {action, style} pairing in `dialogues/`.

`dialogues/<action>.<style>.txt` holds one utterance per line (`#` starts a comment). An
utterance may use {name}, {duration} (the next segment's length, for run and walk) and
{remaining} (what is left of the current segment, for time).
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


def spoken_duration(seconds: float) -> str:
    """Seconds as the robot says them: "5 minutes", "a minute and a half", "90 seconds"."""
    seconds = round(seconds)
    if seconds < 60:
        return f"{seconds} seconds"
    minutes, rest = divmod(seconds, 60)
    if rest == 30:
        return "a minute and a half" if minutes == 1 else f"{minutes} and a half minutes"
    if rest:
        return (
            f"{minutes} minutes and {rest} seconds"
            if minutes > 1
            else f"a minute and {rest} seconds"
        )
    return "1 minute" if minutes == 1 else f"{minutes} minutes"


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
