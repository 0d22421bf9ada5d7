"""The papers' analyses on data that did not come from this database: files read, row by row.

- Companion ratings (paper 002): CSV with `user,condition,activity,survey,q`, one row per user
  and activity (activity names as in the catalogue; its category follows from it); extra
  columns are ignored. Or the paper's appendix as published: one row per user, tab separated,
  `Id`, `Cond`, `Photos_<Activity>_Real|Pred`, ... (decimal commas; Cond 1-3 is C1-C3).
- Events (paper 000's Figs. 4-5 and the Fisher test): another server's `events` export, CSV or
  JSON Lines. A session counts when its `session_started` is a C25K one (it has no `scenario`,
  or `scenario` is `c25k`); its condition is the one that event names, its executed actions are
  its `action_executed` events but runs and walks, the programme's timing (app/research/figures).
- Puzzles (paper 001's pre/post analysis): the `puzzles` export, or any CSV with
  `session_id,participant_code,condition,phase,index,seconds`.

A bad row is refused with its line number (the header is line 1); up to `PROBLEMS_SHOWN` are
listed, and nothing is computed from a file that has one.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import re
import statistics
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

from app.kit import exact
from app.kit.statistics import TestResult, compare_counts
from app.research import figures
from app.scenarios.companion.catalogue import BY_NAME
from app.scenarios.companion.evaluation import Rated

PROBLEMS_SHOWN = 20
MAX_ROWS = 1_000_000  # ratings or puzzles: 24 users x 15 activities is 360 rows
NAME_MAX = 64  # a user's, a condition's or a participant code's length
RATING_COLUMNS = ("user", "condition", "activity", "survey", "q")
EVENT_COLUMNS = ("session_id", "participant_code", "seq", "type", "payload")
PUZZLE_COLUMNS = ("session_id", "participant_code", "condition", "phase", "index", "seconds")


@dataclass(eq=False)
class Refused(ValueError):
    """The file had bad rows: (line, what is wrong), the first `PROBLEMS_SHOWN` of them."""

    problems: list[tuple[int, str]] = field(default_factory=list)
    more: int = 0

    def add(self, line: int, problem: str) -> None:
        if len(self.problems) < PROBLEMS_SHOWN:
            self.problems.append((line, problem))
        else:
            self.more += 1

    def __str__(self) -> str:
        listed = "; ".join(f"line {n}: {p}" for n, p in self.problems)
        return listed + (f"; and {self.more} more" if self.more else "")


def _rows(reader: Any, refused: Refused) -> Iterator[Any]:
    """(line number, row) for each row a csv reader (plain or dict) gives after its header;
    csv's own refusals (a field past its limit, 128 KiB unless raised) and a row past `MAX_ROWS`
    refuse the file."""
    count = 0
    while True:
        line = reader.line_num + 1  # where the row starts (a quoted field may span lines)
        try:
            row = next(reader)
        except StopIteration:
            return
        except csv.Error as error:
            refused.add(line, f"not CSV: {error}")
            raise refused from error
        count += 1
        if count > MAX_ROWS:
            refused.add(line, f"more than {MAX_ROWS} rows")
            raise refused
        yield line, row


def _named_rows(lines: Iterable[str], required: tuple[str, ...], refused: Refused) -> Iterator[Any]:
    """(line number, row) for each CSV row, by column name; a missing column refuses the header."""
    reader = csv.DictReader(iter(lines))
    try:  # csv's own refusals (a field past its limit, 128 KiB unless raised) are bad rows
        header = reader.fieldnames or []
    except csv.Error as error:  # the header is a row too (the fuzzer's 300 KB one-field file)
        refused.add(1, f"not CSV: {error}")
        raise refused from error
    missing = [c for c in required if c not in header]
    if missing:
        refused.add(1, f"missing columns: {', '.join(missing)}")
        raise refused
    yield from _rows(reader, refused)


def _number(text: str | None, low: float, high: float) -> float:
    value = float(text or "")  # ValueError for empty or not a number
    if not math.isfinite(value) or not low <= value <= high:
        raise ValueError(f"{text!r} is not between {low:g} and {high:g}")
    return value


def _name(text: object, what: str) -> str:
    name = "" if text is None else str(text).strip()
    if not name or len(name) > NAME_MAX:
        raise ValueError(f"{what} must be 1-{NAME_MAX} characters")
    return name


Rating = tuple[str, str, str, float, float]  # user, condition, activity, survey, Q


def read_ratings(lines: Iterable[str]) -> list[Rated]:
    """Each user's survey ratings (0-5) and learned Q-values (0-5, Eq. 3's range), from the
    long form (a row per user and activity) or the appendix's wide form (a row per user)."""
    refused = Refused()
    users: dict[str, dict[str, Any]] = {}
    lines = iter(lines)
    first = next(lines, "")
    read = _wide if _is_wide(first) else _long
    for line, found in read(itertools.chain([first], lines), refused):
        if isinstance(found, str):
            refused.add(line, found)
            continue
        user, condition, activity, survey, q = found
        person = users.setdefault(user, {"condition": condition, "survey": {}, "q": {}})
        if person["condition"] != condition:
            refused.add(line, f"user {user} is already in condition {person['condition']}")
        elif activity in person["survey"]:
            refused.add(line, f"user {user} rated {activity} twice")
        else:
            person["survey"][activity], person["q"][activity] = survey, q
    if refused.problems:
        raise refused
    return [Rated(u, p["condition"], p["survey"], p["q"]) for u, p in users.items()]


def _long(lines: Iterable[str], refused: Refused) -> Iterator[tuple[int, Rating | str]]:
    for line, row in _named_rows(lines, RATING_COLUMNS, refused):
        try:
            user, condition = _name(row["user"], "user"), _name(row["condition"], "condition")
            activity = (row["activity"] or "").strip()
            if activity not in BY_NAME:
                raise ValueError(f"unknown activity {activity[:NAME_MAX]!r}")
            survey, q = _number(row["survey"], 0, 5), _number(row["q"], 0, 5)
        except (TypeError, ValueError) as error:
            yield line, str(error)
            continue
        yield line, (user, condition, activity, survey, q)


# Paper 002's appendix (Tables 4-6): a row per user, tab separated, `Id`, `Cond` (or `C`: 1, 2
# or 3 for C1-C3), then `Photos_Animals_Real`, `Photos_Animals_Pred`, ... (the survey and the
# learned Q of each activity), decimals with a comma (4,04).
WIDE_ID, WIDE_CONDITIONS = "id", ("cond", "c")
WIDE_COLUMN = re.compile(r"(photos|videos|music)[ _]+(.+?)[ _]+(real|pred)", re.IGNORECASE)


def _is_wide(header: str) -> bool:
    names = [n.strip().lower() for n in header.replace("\t", ",").split(",")]
    return bool(names) and names[0] == WIDE_ID and any(WIDE_COLUMN.fullmatch(n) for n in names)


def _wide_number(text: str | None) -> float:
    return _number((text or "").strip().replace(",", "."), 0, 5)


def _wide(lines: Iterable[str], refused: Refused) -> Iterator[tuple[int, Rating | str]]:
    lines = iter(lines)
    first = next(lines)
    delimiter = "\t" if "\t" in first else ","
    reader = csv.reader(itertools.chain([first], lines), delimiter=delimiter)
    try:
        header = [n.strip() for n in next(reader)]
    except csv.Error as error:
        refused.add(1, f"not CSV: {error}")
        raise refused from error
    columns: dict[str, dict[str, int]] = {}  # activity -> {"real": i, "pred": j}
    problems = []
    conditions = [i for i, n in enumerate(header) if n.lower() in WIDE_CONDITIONS]
    if not conditions:
        problems.append("missing column: Cond")
    for i, name in enumerate(header):
        matched = WIDE_COLUMN.fullmatch(name)
        if matched is None:
            continue
        category, label, side = (g.lower() for g in matched.groups())
        activity = re.sub(r"[ _]+", "_", label.strip().lower())
        if BY_NAME.get(activity) is None or BY_NAME[activity].category != category:
            problems.append(f"unknown activity {name[:NAME_MAX]!r}")
            continue
        columns.setdefault(activity, {})[side] = i
    problems += [f"{a}: Real and Pred needed" for a, c in columns.items() if len(c) != 2]
    if problems:
        for problem in problems:
            refused.add(1, problem)
        raise refused
    for line, row in _rows(reader, refused):
        if not any(cell.strip() for cell in row):
            continue
        cells = row + [""] * (len(header) - len(row))
        try:
            user = _name(cells[0], "Id")
            condition = _name(cells[conditions[0]], "Cond")
            condition = f"C{condition}" if condition.isdigit() else condition
            for activity, at in columns.items():
                real, pred = cells[at["real"]].strip(), cells[at["pred"]].strip()
                if real == pred == "":
                    continue  # not rated
                found = (_wide_number(real), _wide_number(pred))
                yield line, (user, condition, activity, *found)
        except ValueError as error:
            yield line, str(error)


@dataclass(frozen=True)
class Logged:
    session_id: int
    participant_code: str
    type: str
    payload: dict[str, Any]


COUNTED = ("session_started", "action_executed")  # all Figs. 4-5 need; the rest is skipped


def read_events(lines: Iterable[str], *, jsonl: bool) -> Iterator[Logged]:
    """The events the figures need from an events export (its other rows are not parsed)."""
    refused = Refused()
    if jsonl:
        numbered: Iterable[tuple[int, Any]] = (
            (n, line) for n, line in enumerate(lines, start=1) if line.strip()
        )
    else:
        numbered = _named_rows(lines, EVENT_COLUMNS, refused)
    for line, raw in numbered:
        try:
            row = json.loads(raw) if jsonl else raw
            if not isinstance(row, dict):
                raise ValueError("not a JSON object")
            kind = row.get("type")
            if kind not in COUNTED:
                continue
            payload = row.get("payload")
            payload = json.loads(payload) if isinstance(payload, str) else payload
            if not isinstance(payload, dict):
                raise ValueError("payload is not a JSON object")
            yield Logged(
                int(row["session_id"]),
                _name(row.get("participant_code"), "participant_code"),
                kind,
                payload,
            )
        except (KeyError, TypeError, ValueError, OverflowError, RecursionError) as error:
            refused.add(line, f"{type(error).__name__}: {error}"[:200])
    if refused.problems:
        raise refused


def action_counts(events: Iterable[Logged], *, by: str) -> dict[str, dict[str, int]]:
    """Executed social-support actions per condition or participant, as the server counts."""
    condition: dict[int, str] = {}
    code: dict[int, str] = {}
    per_session: dict[int, dict[str, int]] = {}
    for e in events:
        code[e.session_id] = e.participant_code
        if e.type == "session_started":
            if e.payload.get("scenario", "c25k") == "c25k" and "condition" in e.payload:
                condition[e.session_id] = str(e.payload["condition"])
        elif str(e.payload.get("action_type")) not in figures.TASKS:
            label = f"{e.payload.get('action_type')}/{e.payload.get('style')}"
            mine = per_session.setdefault(e.session_id, {})
            mine[label] = mine.get(label, 0) + 1
    counts: dict[str, dict[str, int]] = {}
    for sid, labels in per_session.items():
        if sid not in condition:
            continue  # not a C25K session (or its start is not in the file)
        group = counts.setdefault(condition[sid] if by == "condition" else code[sid], {})
        for label, n in labels.items():
            group[label] = group.get(label, 0) + n
    return counts


# Figs. 4-5 give every group a share of every label: groups x labels cells. Table II has 14
# social-support pairings and a study a few dozen participants; these caps hold a lab's whole
# history (64,000 cells, ~3 MB of JSON) and refuse a file made to be squared (issue 31: 6,000
# participants each with a label of their own answered 475 MiB and took 3 GB).
MAX_GROUPS = 1000
MAX_LABELS = 64


class TooMany(ValueError):
    """More groups or labels than a figure can show (MAX_GROUPS, MAX_LABELS)."""


def distributions(events: Iterable[Logged], *, by: str) -> dict[str, Any]:
    """Fig. 4 (by condition) or Fig. 5 (by participant), the shape of the server's endpoint."""
    counts = action_counts(events, by=by)
    labels = {label for group in counts.values() for label in group}
    if len(counts) > MAX_GROUPS:
        raise TooMany(f"{len(counts)} groups: at most {MAX_GROUPS} in one figure")
    if len(labels) > MAX_LABELS:
        raise TooMany(f"{len(labels)} action labels: at most {MAX_LABELS} in one figure")
    return figures.shape(counts, by=by)


def compare(counts: dict[str, dict[str, int]], a: str, b: str) -> TestResult:
    """Fisher's exact test (or Freeman-Halton, exact or Monte Carlo) between two groups."""
    missing = [x for x in (a, b) if x not in counts]
    if missing:
        raise KeyError(f"no executed actions for {', '.join(missing)}")
    return compare_counts(counts[a], counts[b])


def read_puzzles(lines: Iterable[str]) -> list[dict[str, Any]]:
    refused = Refused()
    found = []
    for line, row in _named_rows(lines, PUZZLE_COLUMNS, refused):
        try:
            phase = row["phase"]
            if phase not in ("pre", "interaction", "post"):
                raise ValueError(f"phase {str(phase)[:NAME_MAX]!r} is not pre, interaction, post")
            found.append(
                {
                    "session_id": int(row["session_id"]),
                    "participant_code": _name(row["participant_code"], "participant_code"),
                    "condition": _name(row["condition"], "condition"),
                    "phase": phase,
                    "index": int(row["index"]),
                    "seconds": _number(row["seconds"], 0, 86_400),
                }
            )
        except (TypeError, ValueError) as error:  # TypeError: a short row's missing cells
            refused.add(line, str(error))
    if refused.problems:
        raise refused
    return found


def tutor(puzzles: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """Paper 001's pre/post analysis: per session the first pre and first post puzzle's solving
    time and their difference (as the tutor's summary); per condition the mean improvement;
    between two conditions, whether the improvements differ (Mann-Whitney U)."""
    sessions: dict[int, dict[str, Any]] = {}
    for p in sorted(puzzles, key=lambda p: (p["session_id"], p["index"])):
        s = sessions.setdefault(
            p["session_id"],
            {k: p[k] for k in ("session_id", "participant_code", "condition")}
            | {"pre_s": None, "post_s": None, "improvement_s": None},
        )
        key = f"{p['phase']}_s"
        if key in s and s[key] is None:
            s[key] = p["seconds"]
    for s in sessions.values():
        if s["pre_s"] is not None and s["post_s"] is not None:
            s["improvement_s"] = round(s["pre_s"] - s["post_s"], 3)
    improvements: dict[str, list[float]] = {}
    for s in sessions.values():
        if s["improvement_s"] is not None:
            improvements.setdefault(s["condition"], []).append(s["improvement_s"])
    conditions = {
        c: {"sessions": len(v), "mean_improvement_s": statistics.fmean(v)}
        for c, v in sorted(improvements.items())
    }
    test: dict[str, Any] | None = None
    if len(improvements) == 2 and all(len(v) >= 2 for v in improvements.values()):
        (a, xs), (b, ys) = sorted(improvements.items())
        result = exact.mann_whitney(xs, ys)
        test = {"a": a, "b": b, "u": result.statistic, "p": result.p_value}
        test["method"] = result.method
    return {"sessions": list(sessions.values()), "conditions": conditions, "test": test}
