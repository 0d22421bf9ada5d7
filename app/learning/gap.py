"""The instructor's gap between actions, read off its own actions (issue 32).

The time since the robot's last action is the learned gap's alone once there is one: the tree
no longer splits on that feature, and a still moment sooner after an action than the gap is
explained by it, so it weighs `SOON_WEIGHT` only. Pure numpy over the learner's stored columns.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

GAP_QUANTILE = 0.05  # the instructor's gap: this share of its own actions came sooner
GAP_MIN = 10  # actions needed before a gap is read off them
GAP_RECENT = 20  # the instructor's last actions it is read off
# A still moment sooner after the last action than the learned gap: the gap says why nothing
# was done, so it weighs this share of its weight only (issue 32, third stop). Left out
# altogether (finding (b)), the tree saw nothing of a moment week 1's rhythm never let the gap
# pass in (a walk's first quarter) and acted there when week 2's did; counted in full, the
# ticks between an instructor's actions (gap / 10 s of them) outweighed the actions in the
# very leaves of its rules. At 0.1 a rule acted on once a 60 s gap keeps 1 against 0.6.
SOON_WEIGHT = 0.1


def learned_gap(
    own: NDArray[np.bool_], codes: NDArray[np.intp], values: NDArray[np.floating]
) -> float | None:
    """The time since the robot's last action (the feature's stored value) that `GAP_QUANTILE`
    of the instructor's last `GAP_RECENT` own (+1) actions fall below; None before `GAP_MIN` of
    them. `own` marks the stored rows the instructor acted on (not still, reward > 0), `codes`
    and `values` are that feature's bin codes (0: missing) and values, row for row.

    The recent ones only: a gap drifts over the weeks, and one read off all of them lagged the
    instructor's, who then always acted first (a learner silent for 17 minutes of a supervised
    session while its instructor acted 10 times). The value itself, not its bin's lower edge
    (third stop): that edge is up to a bin (1.5 s) sooner than the instructor ever acted, so a
    suggestion made there reached an instructor with a shorter reaction time before its own gap
    had passed, and was told "not now"."""
    rows = np.flatnonzero(own)[-GAP_RECENT:]
    rows = rows[codes[rows] > 0]
    if len(rows) < GAP_MIN:
        return None
    recent = np.sort(values[rows])
    return float(recent[int(GAP_QUANTILE * len(recent))])


def within_gap(
    still: NDArray[np.bool_],
    codes: NDArray[np.intp],
    values: NDArray[np.floating],
    gap: float | None,
) -> NDArray[np.bool_]:
    """Which rows are still moments sooner after the last action than `gap`: still, the
    feature present (code > 0), and its value below the gap's. None of them before a gap."""
    if gap is None:
        return np.zeros(len(still), dtype=bool)
    return still & (codes > 0) & (values < gap)
