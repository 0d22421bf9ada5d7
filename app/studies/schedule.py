"""Paper 000's protocol (Section III.A, Table IV) as a schedule of conditions per session.

- Phase 1, sessions 1-8: ML-S and H alternate, four each; which comes first is counterbalanced
  across participants.
- Phase 2: ML-S only, as the instructor goes on teaching (9-13 sessions in the paper).
- Phase 3: ML-A for two sessions, then H once, then ML-A again (Table IV: 23-24 ML-A, 25 H,
  26-27 ML-A).
"""

from __future__ import annotations

from app.sessions.kinds import Condition

H, MLS, MLA = Condition.HEURISTIC.value, Condition.SUPERVISED.value, Condition.AUTONOMOUS.value
SESSIONS = 27  # the C25K programme: 9 weeks of 3 runs
PHASE3 = 5  # Table IV: sessions 23-27
# Phase 1's eight, at least one of phase 2, and phase 3: 14 with the paper's phase 3.
MIN_SESSIONS = 8 + 1 + PHASE3


def paper_000(
    *, heuristic_first: bool = True, sessions: int = SESSIONS, phase3: int = PHASE3
) -> list[str]:
    """The schedule of one participant; `heuristic_first` is the counterbalanced order."""
    if phase3 < 3:
        raise ValueError("phase 3 needs at least three sessions: ML-A, ML-A, then H")
    if sessions < 8 + 1 + phase3:
        raise ValueError(
            f"the protocol needs at least {8 + 1 + phase3} sessions: 8 for phase 1, 1 for"
            f" phase 2 and {phase3} for phase 3"
        )
    pair = [H, MLS] if heuristic_first else [MLS, H]
    phase1 = pair * 4
    phase2 = [MLS] * (sessions - 8 - phase3)
    phase3_list = [MLA, MLA, H] + [MLA] * (phase3 - 3)
    return phase1 + phase2 + phase3_list


def check(schedule: list[str]) -> list[str]:
    known = {c.value for c in Condition}
    unknown = sorted(set(schedule) - known)
    if unknown:
        raise ValueError(f"unknown conditions: {', '.join(unknown)}")
    if not 1 <= len(schedule) <= SESSIONS:
        raise ValueError(f"a schedule has 1 to {SESSIONS} sessions, this one {len(schedule)}")
    return schedule
