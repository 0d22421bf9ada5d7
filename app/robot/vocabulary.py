"""The robot's commands by name: what an action's performance is made of (the behaviour
manager, the scenarios) and what every adapter carries out (base.py's `Robot`)."""

from __future__ import annotations

SAY, ANIMATE, LEAN, EYE_COLOUR = "say", "animate", "lean", "eye_colour"
ALL_CAPABILITIES = frozenset({SAY, ANIMATE, LEAN, EYE_COLOUR})
