"""`insitu bench simulate`: `insitu simulate`'s seconds per session, this tree against a
baseline commit, in turn in the same sitting (issue 32 item 6).

Each round runs the same `insitu simulate` twice as child processes, once on the baseline's
files (`git archive` of the commit into a temporary folder) and once on this tree's, the order
alternating from round to round, so that a machine that other work loads slows both alike.
For each run: wall time, and CPU time (the child's user + sys, the figure that load disturbs
least). Both runs must write the same results: each `summary.json` without its wall time and
paths, and the `session_event`, `training_instance` and `session` rows (the last without its
real-time `created_at`) hashed in id order; the report says whether they did. Figures, never
assertions: the medians per session and the ratio baseline / this tree.

`same_as`: a commit whose results this tree's must equal, when the baseline's no longer can (a
change since the baseline that meant to change what the learner does, such as issue 32's
tuning of the tree in e37461f): it runs once, first, and this tree's hashes are compared with
its; the baseline's runs are then compared among themselves. Its time is printed, not
in the medians.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import resource
import shlex
import sqlite3
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import app

ROOT = Path(app.__file__).resolve().parent.parent
# What `insitu simulate` reads from the project: the code, seed data, dialogues, migrations.
PATHS = ("app", "seeds", "dialogues", "migrations", "alembic.ini")
# The commit before issue 32 item 6's speed work: 6 s a session on the 39-session run.
BASELINE = "43614ac"
DEFAULT_ARGS = "--participants 2 --sessions 3 --autonomous 1 --seed 7"
SESSION_COLUMNS = (
    "id, participant_id, programme_run_id, condition, status, started_at, ended_at, "
    "end_reason, summary, scenario, study_id"
)
RUN_TIMEOUT_S = 3600  # one child run at most: a 39-session run takes minutes, not an hour


@dataclass(frozen=True, slots=True)
class Run:
    code: str  # "baseline" or "this tree"
    wall_s: float
    cpu_s: float
    sessions: int
    digest: dict[str, str]


def _without_times(value: Any) -> Any:
    if isinstance(value, dict):
        return {
            k: _without_times(v)
            for k, v in value.items()
            if k not in ("wall_s", "database", "plots")
        }
    if isinstance(value, list):
        return [_without_times(v) for v in value]
    return value


def digest(out: Path) -> tuple[dict[str, str], int]:
    """A hash of every result under `out` (each summary, each database's rows) and the number
    of sessions simulated."""
    found: dict[str, str] = {}
    sessions = 0
    for summary in sorted(out.glob("**/summary.json")):
        folder = summary.parent
        name = str(folder.relative_to(out)) or "."
        report = json.loads(summary.read_text())
        sessions += len(report.get("sessions", []))
        text = json.dumps(_without_times(report), sort_keys=True)
        found[f"{name}/summary"] = hashlib.sha256(text.encode()).hexdigest()[:16]
        connection = sqlite3.connect(folder / "insitu.db")
        try:
            for table, columns in (
                ("session_event", "*"),
                ("training_instance", "*"),
                ("session", SESSION_COLUMNS),
            ):
                h = hashlib.sha256()
                rows = 0
                for row in connection.execute(f"SELECT {columns} FROM {table} ORDER BY id"):
                    h.update(repr(row).encode())
                    rows += 1
                found[f"{name}/{table}"] = f"{rows} rows {h.hexdigest()[:16]}"
        finally:
            connection.close()
    return found, sessions


def extract(commit: str, into: Path) -> Path:
    """The files `insitu simulate` needs, as they were at `commit`, under `into`."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--format=tar", commit, *PATHS],
        check=True,
        capture_output=True,
        timeout=120,
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(into, filter="data")
    return into


def run_once(code: str, where: Path, args: list[str], out: Path) -> Run:
    """`insitu simulate ARGS --out OUT` on the code at `where`, in a child process."""
    env = {**os.environ, "PYTHONPATH": str(where)}
    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(name, "1")  # one core, as the targets are stated
    command = [
        sys.executable,
        "-c",
        "import sys; from app.cli import main; sys.exit(main())",
        "simulate",
        *args,
        "--out",
        str(out),
    ]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    done = subprocess.run(
        command, cwd=where, env=env, capture_output=True, text=True, timeout=RUN_TIMEOUT_S
    )
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise RuntimeError(f"{code}: insitu simulate failed:\n{done.stderr[-4000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    found, sessions = digest(out)
    return Run(code, wall, cpu, sessions, found)


def _yes(same: bool) -> str:
    return "yes" if same else "NO"


def _median(runs: list[Run], key: str) -> float:
    return float(statistics.median(getattr(r, key) / max(r.sessions, 1) for r in runs))


def main(
    *,
    baseline: str,
    simulate_args: str,
    rounds: int,
    code: str | None = None,
    same_as: str | None = None,
) -> list[Run]:
    """Run both, `rounds` times each, print every run and the medians; return the runs.
    `code`: a commit to measure instead of the working tree (which may change meanwhile).
    `same_as`: the commit whose results this tree's must equal (default: the baseline's)."""
    args = shlex.split(simulate_args)
    runs: list[Run] = []
    with tempfile.TemporaryDirectory(prefix="insitu-bench-simulate-") as tmp:
        base = extract(baseline, Path(tmp) / "baseline")
        mine = ROOT if code is None else extract(code, Path(tmp) / "code")
        codes = {"baseline": base, "this tree": mine}
        print(f"insitu simulate {simulate_args}: baseline {baseline} against {code or ROOT}")
        reference: Run | None = None
        if same_as is not None:
            where = extract(same_as, Path(tmp) / "same-as")
            reference = run_once(same_as, where, args, Path(tmp) / "same-as-out")
            print(
                f"{same_as} (the results to equal, not in the medians): wall "
                f"{reference.wall_s:.1f} s, CPU {reference.cpu_s:.1f} s, "
                f"{reference.sessions} sessions",
                flush=True,
            )
        print(f"{'round':>5}  {'code':<10} {'wall s':>8} {'CPU s':>8} {'sessions':>8}")
        for n in range(rounds):
            order = ["baseline", "this tree"] if n % 2 == 0 else ["this tree", "baseline"]
            for code in order:
                out = Path(tmp) / f"{code.replace(' ', '-')}-{n}"
                run = run_once(code, codes[code], args, out)
                runs.append(run)
                print(
                    f"{n + 1:>5}  {code:<10} {run.wall_s:>8.1f} {run.cpu_s:>8.1f} "
                    f"{run.sessions:>8}",
                    flush=True,
                )
    old = [r for r in runs if r.code == "baseline"]
    new = [r for r in runs if r.code == "this tree"]
    if reference is None:
        same = all(r.digest == old[0].digest for r in runs)
        print(f"results identical (summaries, events, instances, sessions): {_yes(same)}")
    else:
        same = all(r.digest == reference.digest for r in new)
        print(
            f"this tree's results identical to {same_as}'s (summaries, events, instances, "
            f"sessions): {_yes(same)}; the baseline's runs among themselves: "
            f"{_yes(all(r.digest == old[0].digest for r in old))}, to {same_as}'s: "
            f"{_yes(old[0].digest == reference.digest)}"
        )
    if not same:
        for r in runs if reference is None else [reference, *runs]:
            print(f"  {r.code}: {json.dumps(r.digest)}")
    for key, label in (("wall_s", "wall"), ("cpu_s", "CPU")):
        before, after = _median(old, key), _median(new, key)
        print(
            f"{label} per session (median): baseline {before:.2f} s, this tree {after:.2f} s; "
            f"{before / after:.2f}x"
        )
    return runs
