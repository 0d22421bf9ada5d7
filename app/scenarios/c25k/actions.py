"""Table II of paper 000: the C25K coach's action types, styles, pairings and eye colours."""

from __future__ import annotations

from app.learning.actions import ActionSpace

POSITIVE, CHALLENGING, SYMPATHETIC, NEUTRAL = "positive", "challenging", "sympathetic", "neutral"
STYLES = (POSITIVE, CHALLENGING, SYMPATHETIC, NEUTRAL)

SOCIAL_TYPES = (
    "time",
    "social",
    "performance",
    "reward",
    "check_user",
    "animation",
    "get_closer",
    "back_off",
)
TASK_TYPES = ("run", "walk")

# Table II, row by row; a missing (type, style) is a "-" in the paper: no such action.
PAIRINGS: dict[tuple[str, str], tuple[str, ...]] = {
    ("time", POSITIVE): ("time",),
    ("time", CHALLENGING): ("time",),
    ("time", SYMPATHETIC): ("time",),
    ("social", POSITIVE): ("humour",),
    ("social", CHALLENGING): ("challenge",),
    # Algorithm 2: a sympathetic social action sympathises or challenges, at random.
    ("social", SYMPATHETIC): ("sympathise", "challenge"),
    ("performance", POSITIVE): ("maintain",),
    ("performance", CHALLENGING): ("speed_up",),
    ("performance", SYMPATHETIC): ("speed_down",),
    ("reward", POSITIVE): ("praise",),
    ("reward", SYMPATHETIC): ("praise",),
    ("check_user", SYMPATHETIC): ("check_pre",),
    ("animation", POSITIVE): ("animation",),
    ("get_closer", NEUTRAL): ("get_closer",),
    ("back_off", NEUTRAL): ("back_off",),
    **{(task, style): (task,) for task in TASK_TYPES for style in STYLES},
}

EYE_COLOURS = {POSITIVE: "green", CHALLENGING: "yellow", SYMPATHETIC: "blue", NEUTRAL: "white"}

C25K_ACTIONS = ActionSpace(
    styles=STYLES,
    action_types=SOCIAL_TYPES + TASK_TYPES,
    task_types=frozenset(TASK_TYPES),
    pairings=PAIRINGS,
    eye_colours=EYE_COLOURS,
)
