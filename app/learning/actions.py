"""An action space of {action type, style} pairings, as data (paper 000, Section II.A)."""

from __future__ import annotations

import random
from collections.abc import Mapping
from dataclasses import dataclass, field


class UnknownAction(ValueError):
    """An action type, style or pairing the action space does not have."""


@dataclass(frozen=True, slots=True)
class Action:
    """A concrete action, what the behaviour manager executes."""

    name: str  # e.g. "humour", "speed_up", "run"
    action_type: str
    style: str


@dataclass(frozen=True)
class ActionSpace:
    """Action types × styles; a pairing gives one or more concrete actions, or none."""

    styles: tuple[str, ...]
    action_types: tuple[str, ...]
    task_types: frozenset[str]
    # (action type, style) -> the concrete actions it may give; absent means no such pairing.
    pairings: Mapping[tuple[str, str], tuple[str, ...]]
    eye_colours: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for action_type, style in self.pairings:
            self.check(action_type, style)
        unknown = self.task_types - set(self.action_types)
        if unknown:
            raise UnknownAction(f"task types not among the action types: {sorted(unknown)}")

    def check(self, action_type: str, style: str | None = None) -> None:
        """Raise UnknownAction unless the type (and style, if given) exist."""
        if action_type not in self.action_types:
            raise UnknownAction(
                f"unknown action type {action_type!r}; known: {', '.join(self.action_types)}"
            )
        if style is not None:
            self.check_style(style)

    def check_style(self, style: str) -> None:
        """Raise UnknownAction unless the style exists."""
        if style not in self.styles:
            raise UnknownAction(f"unknown style {style!r}; known: {', '.join(self.styles)}")

    def is_task(self, action_type: str) -> bool:
        """Task actions (run, walk) come from the programme; the others are social support."""
        self.check(action_type)
        return action_type in self.task_types

    @property
    def social_types(self) -> tuple[str, ...]:
        return tuple(t for t in self.action_types if t not in self.task_types)

    def exists(self, action_type: str, style: str) -> bool:
        """Whether Table II has this pairing (unknown names raise)."""
        self.check(action_type, style)
        return (action_type, style) in self.pairings

    def choices(self, action_type: str, style: str) -> tuple[str, ...]:
        """The concrete actions a pairing may give; () when the pairing does not exist."""
        self.check(action_type, style)
        return self.pairings.get((action_type, style), ())

    def resolve(self, action_type: str, style: str, rng: random.Random) -> Action | None:
        """The concrete action of a pairing, drawn with `rng` where it offers several."""
        options = self.choices(action_type, style)
        if not options:
            return None
        name = options[0] if len(options) == 1 else rng.choice(options)
        return Action(name, action_type, style)

    def eye_colour(self, style: str) -> str:
        """The low-level behaviour a style sets."""
        self.check_style(style)
        return self.eye_colours[style]
