"""Issue 23, item 13: every utterance rendered with sample values reads as a sentence should, in
a tone for an anxious beginner.

The robot once told a week-1 walker "You can call me Terminator, because I'm going to make you
run for your life!" and said "Lovely steady work, Jo. a minute and 35 seconds left on this one."
"""

from __future__ import annotations

import itertools
import re
import string

import pytest

from app.behaviour.dialogues import Dialogues, spoken_duration

DIALOGUES = Dialogues()
# Every value a placeholder takes: segment lengths of the programme and what is left of one
# (20 s to 5 min, so "a minute and a half" and "a minute and 35 seconds" both come up), names,
# and the nonogram's cells.
SAMPLES = {
    "name": ["Jo", "Priya"],
    "duration": [spoken_duration(s) for s in (60, 90, 120, 150, 180, 300)],
    "remaining": [spoken_duration(s) for s in (1, 20, 45, 60, 61, 90, 95, 150, 300)],
    "part": ["warm-up", "walk", "run", "cool-down"],
    "row": ["3"],
    "column": ["7"],
}
# Words a nervous beginner should never hear from their coach.
HARSH = ("terminator", "for your life", "kill", "die", "lazy", "weak", "pathetic", "no excuses",
         "prove me", "don't hold back", "everything you've got", "no easing off")  # fmt: skip
SENTENCE_START = re.compile(r"(?:^|[.!?]\s+)(\S)")


def rendered(line: str) -> list[str]:
    """The line with every combination of sample values its placeholders take."""
    names = sorted({f for _, f, _, _ in string.Formatter().parse(line) if f})
    if not names:
        return [line]
    choices = [SAMPLES[n] for n in names]
    return [line.format(**dict(zip(names, v, strict=True))) for v in itertools.product(*choices)]


ALL = [
    (f"{action}.{style}", text)
    for action, style in DIALOGUES.pairings()
    for line in DIALOGUES.lines(action, style)
    for text in rendered(line)
]


def test_every_pairing_has_several_lines_and_every_line_renders() -> None:
    assert len(DIALOGUES.pairings()) == 34  # 26 of Table II and paper 001, 8 warm-up and cool-down
    for action, style in DIALOGUES.pairings():
        assert len(DIALOGUES.lines(action, style)) >= 5, (action, style)
    lines = sum(len(DIALOGUES.lines(a, s)) for a, s in DIALOGUES.pairings())
    # each line at least once, and the ones with placeholders once per combination of values
    assert len(ALL) > lines >= 34 * 5


@pytest.mark.parametrize(("pairing", "text"), ALL)
def test_a_sentence_starts_with_a_capital_and_ends_with_a_stop(pairing: str, text: str) -> None:
    for first in SENTENCE_START.findall(text):
        assert first.isupper() or first.isdigit() or first in "“\"'", (pairing, text)
    assert text[-1] in ".!?", (pairing, text)
    assert "  " not in text and " ," not in text and " ." not in text, (pairing, text)
    assert not re.search(r"\bok\b", text), (pairing, text)  # "OK"


@pytest.mark.parametrize(("pairing", "text"), ALL)
def test_nothing_harsh_for_an_anxious_beginner(pairing: str, text: str) -> None:
    lowered = text.lower()
    assert not [w for w in HARSH if re.search(rf"\b{re.escape(w)}\b", lowered)], (pairing, text)


def test_the_review_catches_what_the_robot_once_said() -> None:
    once = "Lovely steady work, Jo. a minute and 35 seconds left on this one."
    assert [c for c in SENTENCE_START.findall(once) if not c.isupper()] == ["a"]
    assert re.search(r"\bterminator\b", "You can call me Terminator".lower())


def test_a_length_is_never_an_adjective() -> None:
    # "a {duration} warm-up walk" said "a 5 minutes warm-up walk"; "a walk of 5 minutes" reads
    # right for every length spoken_duration gives ("a minute and a half" too).
    adjective = re.compile(r"\{duration\} (?:run|walk|warm-up|cool-down)")
    found = [
        (f"{a}.{s}", line)
        for a, s in DIALOGUES.pairings()
        for line in DIALOGUES.lines(a, s)
        if adjective.search(line)
    ]
    assert found == []
    assert adjective.search("We start with a {duration} warm-up walk.")


def test_no_line_opens_as_if_something_came_before() -> None:
    # Any line may be the first a person hears: the tutor's first support once opened "But
    # please don't worry" (issue 33, item 13).
    opens = re.compile(r"^(?:but|and|so|also|then)\b", re.IGNORECASE)
    found = [(f"{a}.{s}", t) for a, s in DIALOGUES.pairings() for t in DIALOGUES.lines(a, s)]
    assert [f for f in found if opens.match(f[1])] == []
    assert opens.match("But please don't worry, I am here for you.")


def test_every_time_line_names_the_part_it_counts_down() -> None:
    # "only 3 minutes and 36 seconds to go!" in the warm-up read as the whole run (issue 33).
    for style in ("positive", "challenging", "sympathetic"):
        for line in DIALOGUES.lines("time", style):
            assert "{remaining}" in line and "{part}" in line, (style, line)


def test_one_second_is_singular() -> None:
    assert spoken_duration(1) == "1 second"
    assert spoken_duration(61) == "a minute and 1 second"
    assert spoken_duration(121) == "2 minutes and 1 second"
    assert spoken_duration(2) == "2 seconds"
