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


def paper_000(
    *, heuristic_first: bool = True, sessions: int = SESSIONS, phase3: int = 5
) -> list[str]:
    """The schedule of one participant; `heuristic_first` is the counterbalanced order."""
    if sessions < 8 + 1 + 3:
        raise ValueError("the protocol needs at least 12 sessions: 8, 1 and 3 for its phases")
    if not 3 <= phase3 <= sessions - 9:
        raise ValueError("phase 3 needs at least three sessions and phase 2 at least one")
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
