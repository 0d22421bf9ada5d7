"""The pictures a participant picks at enrolment, one of the vendored Twemoji animals.

The kiosk shows a picture, not a name, on a screen anyone can walk up to (issue 23, item 9); each
name here is a file `frontend/vendor/twemoji/<name>.svg` (CC-BY 4.0, see its README).
"""

from __future__ import annotations

from typing import Literal, get_args

IconName = Literal[
    "fox", "owl", "hare", "tortoise", "swan", "cat", "dog", "panda", "koala", "tiger", "lion",
    "hedgehog", "parrot", "octopus", "bee", "butterfly", "dolphin", "whale", "snail", "frog",
    "penguin", "flamingo", "bear", "chipmunk", "otter",
]  # fmt: skip
ICONS: tuple[str, ...] = get_args(IconName)
