"""What `insitu simulate` reports: does the learner do what the expert would, when and for whom?

Computed from the log the run wrote, as a researcher would (events of the sessions), plus the
moments the simulated expert would have acted in the autonomous sessions, which only the
simulation knows: each tick where it wanted an action, with that action. Those ticks read the
expert's own gap `WINDOW_S` short (the driver asks with `slack_s=WINDOW_S`): a learner that acts
half a second before the gap restarts it, so without the slack it could never be near a moment.

- `within_10_s`: autonomous actions within `WINDOW_S` of a tick where the expert wanted any action
  (of the sessions where it wanted one); `precision`: of every autonomous action, those within
  `WINDOW_S` of a tick where the expert wanted the same action type *and* style.
- `expert_moments_met_within_10_s`: moments (the onset of a run of wanting ticks) with any robot
  action within `WINDOW_S`; `recall`: with the action wanted at the onset. The onset is read the
  gap's slack early, so the late side of a moment reaches that much further (`WINDOW_S` + the
  slack after the onset), as long as the expert still wanted it (`WINDOW_S` after its last
  wanting tick): an instructor whose gap is 57 s wants from 47 s on (read short), and a learner
  acting at 58 s, a second after the instructor's own gap, met it.
"""

from __future__ import annotations

import bisect
import statistics
from collections import Counter
from collections.abc import Mapping, Sequence
from datetime import datetime
from typing import Any

from app.kit.statistics import compare_counts, distribution, jensen_shannon

TASKS = ("run", "walk")
OWN = ("initiated", "accepted")  # the expert's own choices: exemplars and what it accepted
WINDOW_S = 10.0  # "near a moment": the team's window, and the slack on the expert's gap
GAP_SLACK_S = WINDOW_S  # how much short the driver reads the expert's gap (`slack_s`)
Mark = tuple[datetime, str]  # a tick where the expert wanted to act, and the label it wanted


def label(payload: Mapping[str, Any]) -> str:
    return f"{payload['action_type']}/{payload['style']}"


def _minutes(seconds: float) -> float:
    return max(seconds, 1e-9) / 60


def summarise(
    sessions: Sequence[Mapping[str, Any]],
    events: Mapping[int, Sequence[tuple[datetime, str, Mapping[str, Any]]]],
    would_act: Mapping[int, Sequence[Mark]],
    *,
    pair: tuple[int, int] | None,
    seed: int,
) -> dict[str, Any]:
    """`sessions`: `{"session_id", "participant_id", "mode", "round", "elapsed_s"}` in order;
    `events`: each session's `(at, type, payload)`; `would_act`: the expert's wanting ticks."""
    acceptance: list[float | None] = []
    by_round: dict[int, list[float]] = {}
    supervised_s = autonomous_s = 0.0
    learner_suggestions = expert_actions = autonomous_actions = 0
    expert_counts: Counter[str] = Counter()
    autonomous_counts: Counter[str] = Counter()
    per_person: dict[int, Counter[str]] = {}
    gaps: list[float] = []
    caught = moments = recalled = precise = 0
    for s in sessions:
        sid, log = s["session_id"], events.get(s["session_id"], ())
        decisions = [
            p for _, kind, p in log if kind == "decision" and p["action_type"] not in TASKS
        ]
        if s["mode"] == "supervised":
            supervised_s += s["elapsed_s"]
            # Answered by the instructor (accepted, refused, not now) or by silence (timed
            # out and ran); a suggestion withdrawn for the programme's cue was never answered.
            answered = [
                d for d in decisions if d["origin"] == "learner" and d["outcome"] != "withdrawn"
            ]
            learner_suggestions += sum(d["origin"] == "learner" for d in decisions)
            accepted = sum(d["outcome"] == "accepted" for d in answered)
            acceptance.append(round(accepted / len(answered), 4) if answered else None)
            if answered and "round" in s:
                by_round.setdefault(s["round"], []).append(accepted / len(answered))
            own = [d for d in decisions if d["outcome"] in OWN]
            expert_actions += len(own)
            expert_counts.update(label(d) for d in own)
            continue
        autonomous_s += s["elapsed_s"]
        acted = [
            (at, p)
            for at, kind, p in log
            if kind == "action_executed"
            and p["origin"] == "learner"
            and p["action_type"] not in TASKS
        ]
        autonomous_actions += len(acted)
        autonomous_counts.update(label(p) for _, p in acted)
        per_person.setdefault(s["participant_id"], Counter()).update(label(p) for _, p in acted)
        wanting = sorted((m.timestamp(), want) for m, want in would_act.get(sid, ()))
        marks = [t for t, _ in wanting]
        by_label: dict[str, list[float]] = {}
        for t, want in wanting:
            by_label.setdefault(want, []).append(t)
        done = sorted((at.timestamp(), label(p)) for at, p in acted)
        times = [t for t, _ in done]
        for t, did in done:
            near = _nearest(marks, t)
            if near is not None:
                gaps.append(near)
                same = _nearest(by_label.get(did, []), t)
                precise += same is not None and same <= WINDOW_S
        did_at: dict[str, list[float]] = {}
        for t, did in done:
            did_at.setdefault(did, []).append(t)
        for onset, want, last in _onsets(wanting):
            moments += 1
            late = min(onset + WINDOW_S + GAP_SLACK_S, last + WINDOW_S)
            caught += _within(times, onset, late=late)
            recalled += _within(did_at.get(want, []), onset, late=late)
    learner_rate = round(
        autonomous_actions / _minutes(autonomous_s)
        if autonomous_s
        else learner_suggestions / _minutes(supervised_s),
        4,
    )
    report: dict[str, Any] = {
        "acceptance_by_session": acceptance,
        "acceptance_by_round": [round(statistics.fmean(by_round[r]), 4) for r in sorted(by_round)],
        # The learner's rate: its own actions when it ran alone, else what it suggested.
        "learner_actions_per_minute": learner_rate,
        "learner_actions_of": "autonomous" if autonomous_s else "supervised",
        "suggestions_per_minute": learner_rate,  # the old name of the same figure, for readers
        "expert_actions_per_minute": round(expert_actions / _minutes(supervised_s), 4)
        if supervised_s
        else None,
        "rates": {
            "supervised_learner_suggestions_per_minute": round(
                learner_suggestions / _minutes(supervised_s), 4
            )
            if supervised_s
            else None,
            "autonomous_actions_per_minute": round(autonomous_actions / _minutes(autonomous_s), 4)
            if autonomous_s
            else None,
            "supervised_minutes": round(supervised_s / 60, 2),
            "autonomous_minutes": round(autonomous_s / 60, 2),
        },
        "expert_distribution": distribution(expert_counts),
        "autonomous_distribution": distribution(autonomous_counts),
    }
    if expert_counts and autonomous_counts:
        report["distribution_divergence"] = round(
            jensen_shannon(distribution(expert_counts), distribution(autonomous_counts)), 4
        )
    else:
        report["distribution_divergence"] = None
    if pair is not None and all(p in per_person for p in pair):
        result = compare_counts(per_person[pair[0]], per_person[pair[1]], seed=seed)
        report["personalisation_p"] = result.p_value
        report["personalisation"] = {
            "participants": list(pair),
            "method": result.method,
            "columns": result.columns,
            "table": result.table,
        }
    else:
        report["personalisation_p"] = None
    report["timing"] = {
        "actions": len(gaps),
        "median_s_to_expert_moment": round(statistics.median(gaps), 2) if gaps else None,
        "p90_s_to_expert_moment": round(sorted(gaps)[int(0.9 * (len(gaps) - 1))], 2)
        if gaps
        else None,
        "within_10_s": round(sum(g <= WINDOW_S for g in gaps) / len(gaps), 4) if gaps else None,
        # Every autonomous action counts here, also those of a session where the expert wanted
        # nothing at all (`within_10_s` leaves those out, as it always has).
        "precision": round(precise / autonomous_actions, 4) if autonomous_actions else None,
        "expert_moments": moments,
        "expert_moments_met_within_10_s": round(caught / moments, 4) if moments else None,
        "recall": round(recalled / moments, 4) if moments else None,
    }
    return report


def _nearest(times: Sequence[float], t: float) -> float | None:
    """How far `t` is from the nearest of the sorted `times` (None: there are none)."""
    i = bisect.bisect_left(times, t)
    near = [abs(t - times[j]) for j in (i - 1, i) if 0 <= j < len(times)]
    return min(near) if near else None


def _within(times: Sequence[float], t: float, *, late: float | None = None) -> bool:
    """Whether one of the sorted `times` lies from `WINDOW_S` before `t` to `late` (default
    `WINDOW_S` after it), inclusive."""
    i = bisect.bisect_left(times, t - WINDOW_S)
    return i < len(times) and times[i] <= (t + WINDOW_S if late is None else late)


def _onsets(
    wanting: Sequence[tuple[float, str]], *, gap_s: float = 5.0
) -> list[tuple[float, str, float]]:
    """The starts of runs of ticks where the expert wanted to act (one moment per run), each
    with the action it wanted at the start and the run's last tick."""
    onsets: list[tuple[float, str, float]] = []
    last: float | None = None
    for m, want in wanting:
        if last is None or m - last > gap_s:
            onsets.append((m, want, m))
        onsets[-1] = (*onsets[-1][:2], m)
        last = m
    return onsets
