"""The fifteen activities of paper 002 (Section 4.5) and the content the project ships for them.

Nothing is downloaded: every item is generated from its activity and number. Photos are SVG
scenes drawn by the kiosk from a seed, videos are short generated animations, music is a melody
the kiosk plays with WebAudio, each in the activity's own palette, tempo and scale. Photos show 8
items for 5 s each (40 s); a video or a song runs about three minutes, its length drawn per item.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

PHOTO_ITEMS = 8  # eight photos, 5 s each: 40 s (Section 4.5)
PHOTO_S = 5.0
POOL = 24  # items per activity to draw from
NO_REPEAT = 5  # the last five items of an activity are not drawn again


@dataclass(frozen=True)
class Activity:
    name: str
    category: str  # photos, videos, music
    label: str  # what the kiosk shows and the robot says
    spoken: str = ""  # the label in a sentence, where the menu's word alone reads badly

    @property
    def do(self) -> str:
        """What the person will do, as the robot says it: "listen to some noise" (issue 33,
        item 13: it said "Next, let's enjoy noise.")."""
        return f"{VERBS[self.category][0]} {self.spoken or self.label}"

    @property
    def doing(self) -> str:
        """The same as it goes on: "How much did you like watching a comedy sketch?" (it said
        "How much did you like to watch a comedy sketch?")."""
        return f"{VERBS[self.category][1]} {self.spoken or self.label}"


# Each category's verb, plain and in its -ing form.
VERBS = {
    "photos": ("look at", "looking at"),
    "videos": ("watch", "watching"),
    "music": ("listen to", "listening to"),
}


ACTIVITIES: tuple[Activity, ...] = (
    Activity("animals", "photos", "photos of animals"),
    Activity("landscapes", "photos", "photos of landscapes"),
    Activity("monuments", "photos", "photos of monuments"),
    Activity("sad", "photos", "photos of sad moments"),
    Activity("cooking", "videos", "a cooking video"),
    Activity("film_trailers", "videos", "a film trailer"),
    Activity("funny", "videos", "a funny video"),
    Activity("comedy", "videos", "a comedy sketch"),
    Activity("sport", "videos", "a sport video"),
    Activity("spanish_pop", "music", "Spanish pop"),
    Activity("english_pop", "music", "English pop"),
    Activity("latin", "music", "Latin music"),
    Activity("spanish_rock", "music", "Spanish rock"),
    Activity("english_rock", "music", "English rock"),
    Activity("noise", "music", "noise", spoken="some noise"),
)
BY_NAME = {a.name: a for a in ACTIVITIES}
CATEGORIES = ("photos", "videos", "music")


def in_category(category: str) -> list[str]:
    return [a.name for a in ACTIVITIES if a.category == category]


@dataclass(frozen=True)
class Item:
    activity: str
    number: int
    seconds: float  # how long it runs

    def public(self) -> dict[str, object]:
        return {"activity": self.activity, "number": self.number, "seconds": self.seconds}


def item(activity: str, number: int) -> Item:
    """Item `number` of an activity; a video's or song's length is fixed by its number."""
    a = BY_NAME[activity]
    if a.category == "photos":
        return Item(activity, number, PHOTO_S)
    rng = random.Random(f"{activity}:{number}")
    return Item(activity, number, float(rng.randint(150, 210)))  # "around 3 min"


def draw(activity: str, *, recent: list[int], rng: random.Random) -> list[Item]:
    """What one run of the activity shows: eight photos or one video or song, avoiding the items
    among the last `NO_REPEAT` shown (Section 4.5: "remembering the last five items")."""
    a = BY_NAME[activity]
    avoid = set(recent[-NO_REPEAT:])
    pool = [n for n in range(POOL) if n not in avoid]
    count = PHOTO_ITEMS if a.category == "photos" else 1
    return [item(activity, n) for n in rng.sample(pool, count)]
