"""`insitu bench server`: the real server under load, over real websockets on loopback.

The server runs as its own process (`insitu serve`, SQLite in a temporary folder, a mock robot,
no simulated sensors), so its CPU time and memory are its own. Each simulated session has a
tablet (an instructor: it answers suggestions after a reaction time and initiates now and then),
a kiosk and a sensor device posting heart rate and speed at 2 Hz. Measured:

- `sensor_to_tablet_ms`: from a reading leaving the device to the first state carrying it
  reaching the tablet. It includes waiting for the state analyser's next 2 Hz tick (0-500 ms,
  the paper's rate), so it cannot fall below that wait; `tick_to_tablet_ms` is the server's own
  part, from the tick's timestamp to the tablet.
- `suggestion_to_tablet_ms`: from a suggestion's creation (its event's timestamp) to the tablet.
- `events_lost`: events the log holds that a tablet never received (every `seq` from 1 to the
  last must arrive once).
- `mb_per_session`, `cpu_per_session`: the server's resident memory growth and CPU time over the
  run, divided by the sessions.
- the learner's decision time at the instance count the run reached.
- `floor`, `p99_of_floor`: the transport's floor (app/bench/floor.py), run before and after,
  and each p99 as a multiple of the lower; `machine`: which machine, and how loaded.
"""

from __future__ import annotations

import asyncio
import contextlib
import gc
import json
import os
import random
import secrets
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import websockets

from app.bench import enrol, floor, process, sockets
from app.bench.collections import collected, collections
from app.bench.process import percentiles

TICK_S = 0.5
SETTING_UP = 16  # sessions opening their three sockets at once


@dataclass
class Measured:
    sensor_ms: list[float] = field(default_factory=list)
    tick_ms: list[float] = field(default_factory=list)
    suggestion_ms: list[float] = field(default_factory=list)
    lost: int = 0
    received: int = 0
    suggestions: int = 0
    state_bytes: list[int] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    ended_by_server: int = 0  # sessions ended before the bench stopped them
    not_started: int = 0  # session.start not answered within the wait
    sessions: int = 0


def _at(event: dict[str, Any]) -> float:
    return datetime.fromisoformat(event["event"]["at"]).timestamp()


async def _session(
    url: str,
    *,
    tablet_url: str,
    token: str,
    device_auth: dict[str, Any],
    participant_id: int,
    seconds: float,
    seed: int,
    measured: Measured,
    started: asyncio.Event,
    signed_in: asyncio.Queue[None],
    setting_up: asyncio.Semaphore,
) -> None:
    ws_url = url.replace("http", "ws") + "/ws"
    rng = random.Random(seed)
    # The kiosk and the sensor at the treadmill talk to the process that runs the session; the
    # tablet may be on another (several processes: its commands are relayed to the owner).
    # Each socket signs in as soon as it is open, as a real client does: the server closes one
    # that has not within 10 s (4001), which a device socket opened beside two others and
    # signed in after theirs were answered outlasted at 400 sessions on a loaded machine.
    # SETTING_UP sessions at a time: of 600 sockets opened at once on two loaded servers many
    # outlasted the deadline (a gym's tablets and kiosks do not all open in the same second).
    async with setting_up:
        tablet, kiosk, device = await asyncio.gather(
            sockets.signed_in(tablet_url.replace("http", "ws") + "/ws", token=token),
            sockets.signed_in(ws_url, kiosk=True),
            sockets.signed_in(ws_url, **device_auth),
        )
    signed_in.put_nowait(None)
    await started.wait()
    # People do not step on their treadmills in the same millisecond: starts spread over 2 s.
    await asyncio.sleep(rng.uniform(0, 2.0))
    try:
        sid = (await kiosk.call("session.start", participant_id=participant_id))["session_id"]
    except TimeoutError as error:  # an overloaded server: this session never ran
        measured.errors.append(f"session.start: {sockets.said(error)}")
        measured.not_started += 1
        for s in (tablet, kiosk, device):
            await s.close()
        return
    sent: dict[int, float] = {}  # bpm value -> when it left the device
    answered: set[str] = set()
    answers: list[asyncio.Task[Any]] = []

    def seen(arrived: float, message: dict[str, Any]) -> None:
        event = message["event"]
        if event["type"] == "state":
            measured.tick_ms.append((arrived - _at(message)) * 1e3)
            measured.state_bytes.append(tablet.size)
            bpm = event.get("heart_rate_bpm")
            if bpm is not None and int(bpm) in sent:
                measured.sensor_ms.append((arrived - sent.pop(int(bpm))) * 1e3)
            pending = event.get("pending")
            if pending and pending not in answered:
                answered.add(pending)
                answers.append(asyncio.create_task(_answer(tablet, sid, pending, rng)))
        elif event["type"] == "suggestion":
            measured.suggestion_ms.append((arrived - _at(message)) * 1e3)
            measured.suggestions += 1

    tablet.on_event = seen
    try:
        await tablet.call("session.subscribe", session_id=sid, after_seq=0)
        await kiosk.call("session.subscribe", session_id=sid, after_seq=0)
    except TimeoutError as error:  # carried on: its live events may still come
        measured.errors.append(f"session.subscribe: {sockets.said(error)}")
    k = rng.randrange(90)
    end = time.monotonic() + seconds
    next_initiative = time.monotonic() + rng.uniform(15, 30)
    while time.monotonic() < end:
        bpm = 80 + k % 90  # a value no other reading in flight carries
        k += 1
        sent[bpm] = time.time()
        try:
            await device.call(
                "reading.submit", session_id=sid, reading={"kind": "heart_rate", "bpm": bpm}
            )
            await device.call(
                "reading.submit",
                session_id=sid,
                reading={"kind": "speed", "value": round(rng.uniform(5, 9), 2), "unit": "kmh"},
            )
        except (RuntimeError, TimeoutError, websockets.ConnectionClosed) as error:
            measured.errors.append(sockets.said(error))
        if time.monotonic() >= next_initiative:
            next_initiative += rng.uniform(15, 30)
            action = rng.choice(
                [("time", "positive"), ("reward", "positive"), ("social", "challenging")]
            )
            try:
                await tablet.call(
                    "action.initiate", session_id=sid, action_type=action[0], style=action[1]
                )
            except (RuntimeError, TimeoutError, websockets.ConnectionClosed) as error:
                measured.errors.append(sockets.said(error))
        # 2 Hz on average, in no fixed phase with the server's tick, as a real strap or treadmill
        await asyncio.sleep(rng.uniform(0.5 * TICK_S, 1.5 * TICK_S))
    await asyncio.gather(*answers, return_exceptions=True)
    try:  # a refused stop is one command error among the run's, not the end of the bench
        await tablet.call("session.stop", session_id=sid, reason="bench finished")
    except (RuntimeError, TimeoutError, websockets.ConnectionClosed) as error:
        measured.errors.append(sockets.said(error))
    with contextlib.suppress(TimeoutError):
        await asyncio.wait_for(tablet.ended.wait(), 10)
    ended = [m["event"] for _, m in tablet.events if m["event"]["type"] == "session_ended"]
    if ended and ended[-1].get("reason") != "bench finished":
        measured.ended_by_server += 1  # the watchdog ended it (its loop stuck 4 times), say
    seqs = [m["seq"] for _, m in tablet.events]
    last = max(seqs, default=0)
    measured.received += len(set(seqs))
    measured.lost += last - len(set(seqs))
    for s in (tablet, kiosk, device):
        await s.close()


async def _answer(tablet: sockets.Socket, sid: int, suggestion_id: str, rng: random.Random) -> None:
    await asyncio.sleep(rng.uniform(0.8, 2.5))  # the instructor's reaction time
    # it timed out first (passive acceptance), or the run ended and the socket with it
    with contextlib.suppress(RuntimeError, TimeoutError, websockets.ConnectionClosed):
        await tablet.call(
            "suggestion.answer",
            session_id=sid,
            suggestion_id=suggestion_id,
            answer=rng.choice(["accept", "accept", "refuse"]),
        )


def _decision_ms(database: Path) -> dict[str, Any]:
    """The dual learner rebuilt from the run's instances, and one decision's time."""
    from app.db import create_engine, create_sessionmaker
    from app.learning.dual import DualLearner
    from app.learning.service import load_instances
    from app.scenarios.c25k.actions import C25K_ACTIONS
    from app.scenarios.c25k.state import C25K_SCHEMA

    async def load() -> Any:
        engine = create_engine(f"sqlite+aiosqlite:///{database}")
        async with create_sessionmaker(engine)() as db:
            instances = await load_instances(db, feature_schema_version=C25K_SCHEMA.version)
        await engine.dispose()
        return instances

    instances = asyncio.run(load())
    learner = DualLearner.rebuild(C25K_ACTIONS, C25K_SCHEMA, instances)
    rng = random.Random(0)
    samples = []
    for _ in range(200):
        state = [rng.random() for _ in range(20)]
        start = time.perf_counter()
        learner.decide(state)
        samples.append((time.perf_counter() - start) * 1e3)
    return {"instances": len(instances), "decision_ms": percentiles(samples)}


async def _drive(
    urls: list[str],
    *,
    token: str,
    device_auths: list[dict[str, Any]],
    people: list[int],
    seconds: float,
    seed: int,
    pids: list[int],
    metrics_token: str | None = None,
) -> dict[str, Any]:
    measured = Measured(sessions=len(people))
    started = asyncio.Event()
    signed_in: asyncio.Queue[None] = asyncio.Queue()
    setting_up = asyncio.Semaphore(SETTING_UP)
    # The client's own full collections (up to 90 ms here) would count as the server's latency.
    gc.collect()
    gc.freeze()
    tasks = [
        asyncio.create_task(
            _session(
                urls[n % len(urls)],
                tablet_url=urls[(n + 1) % len(urls)],
                token=token,
                device_auth=device_auths[n % len(device_auths)],
                participant_id=p,
                seconds=seconds,
                seed=seed * 7919 + n,
                measured=measured,
                started=started,
                signed_in=signed_in,
                setting_up=setting_up,
            )
        )
        for n, p in enumerate(people)
    ]
    # Every socket open and signed in before the clock starts (issue 35: at 400-500 sessions,
    # 1,200-1,500 sockets' auth takes longer than the second this used to wait, and their
    # sign-ins were counted in the run's CPU and latency).
    signing_in = time.monotonic()
    for _ in people:
        getter = asyncio.ensure_future(signed_in.get())
        await asyncio.wait([getter, *tasks], return_when=asyncio.FIRST_COMPLETED)
        if not getter.done():  # a session failed before signing in: its error ends the bench
            getter.cancel()
            for t in tasks:
                if t.done():
                    t.result()
    sign_in_s = time.monotonic() - signing_in
    await asyncio.sleep(0.5)  # the last answers written and read

    def rss() -> float:
        return sum(process.rss_mb(pid) for pid in pids)

    def cpu_now() -> float:
        return sum(process.cpu_s(pid) for pid in pids)

    collected_before = await collections(urls, metrics_token)
    rss_before, cpu_before, wall_before = rss(), cpu_now(), time.monotonic()
    started.set()
    rss_peak = rss_before
    while not all(t.done() for t in tasks):
        await asyncio.sleep(1.0)
        rss_peak = max(rss_peak, rss())
    for t in tasks:
        t.result()
    cpu = cpu_now() - cpu_before
    wall = time.monotonic() - wall_before
    in_run = collected(collected_before, await collections(urls, metrics_token))
    n = len(people)
    return {
        "sessions": n,
        "seconds": seconds,
        "sensor_to_tablet_ms": percentiles(measured.sensor_ms),
        "tick_to_tablet_ms": percentiles(measured.tick_ms),
        "suggestion_to_tablet_ms": percentiles(measured.suggestion_ms),
        "suggestions": measured.suggestions,
        # The floor's messages are this long (app/bench/floor.py): the median state event.
        "state_bytes": round(statistics.median(measured.state_bytes))
        if measured.state_bytes
        else None,
        "events_received": measured.received,
        "events_lost": measured.lost,
        "command_errors": len(measured.errors),
        "sessions_ended_by_server": measured.ended_by_server,
        "sessions_not_started": measured.not_started,
        # "command: code" of each kind of error (the messages name sessions: one line a kind)
        "command_error_kinds": sorted({": ".join(e.split(": ")[:2]) for e in measured.errors}),
        "servers": len(urls),
        "sign_in_s": round(sign_in_s, 2),  # every session's three sockets, before the clock
        # Memory and CPU of the server processes this run started (unknown for --servers).
        "server_rss_mb": {"idle": round(rss_before, 1), "peak": round(rss_peak, 1)}
        if pids
        else None,
        "mb_per_session": round((rss_peak - rss_before) / n, 3) if pids else None,
        "cpu_per_session": round(cpu / wall / n, 5) if pids else None,  # fraction of one core
        "server_cpu_s": round(cpu, 2) if pids else None,
        # The server's CPU per state its tablets received (all its work included): unlike the
        # share of a core, it does not move with how long the run's start and stop took.
        "cpu_ms_per_state": round(cpu * 1e3 / len(measured.tick_ms), 3)
        if pids and measured.tick_ms
        else None,
        # The server's garbage collections in the run, by generation (young, middle, full):
        # how many, the loop's time in them, and the longest since it started (its /metrics).
        "collections": in_run,
    }


def server_env(database_url: str, *, metrics_token: str | None = None) -> dict[str, str]:
    """The variables of a bench's `insitu serve`: this database, the demo accounts, the mock
    robot, no simulated sensors (the bench's devices post the readings); `metrics_token`: its
    /metrics for the bench (the garbage collector's figures)."""
    metrics = {} if metrics_token is None else {"APP_METRICS_TOKEN": metrics_token}
    return metrics | {
        "APP_DATABASE_URL": database_url,
        "APP_ENVIRONMENT": "development",
        "APP_SEED_DEMO_DATA": "true",
        "APP_SESSION__SIMULATED_SENSORS": "false",
        "APP_ROBOT__KIND": "mock",
        # One sign-in serves every session's tablet (and, with --servers, its sensor): up to
        # one socket a session on one account, past the 32 a person needs.
        "APP_AUTH__SOCKETS_PER_PRINCIPAL": "100000",
    }


def run(
    *,
    sessions: int,
    seconds: float,
    seed: int = 0,
    json_path: Path | None = None,
    servers: list[str] | None = None,
    pids: list[int] | None = None,
    staff: tuple[str, str] = enrol.STAFF,
    pin: bool = True,
    floor_seconds: float = 10.0,
) -> dict[str, Any]:
    """Against `servers` if given (already running, sharing one database; the sensors post as
    the instructor, typing readings in), else against an `insitu serve` started here (`pin`: on
    one core of its own, where there are two or more), between two runs of the transport's
    floor of `floor_seconds` each (0: none) to the same number of tablets, pinned the same."""
    if servers:
        token, people = enrol.people(servers[0], sessions=sessions, seed=seed, staff=staff)
        print(
            f"  {sessions} sessions on {len(servers)} servers for {seconds:g} s ...",
            file=sys.stderr,
        )
        report = asyncio.run(
            _drive(
                servers,
                token=token,
                device_auths=[{"token": token}],
                people=people,
                seconds=seconds,
                seed=seed,
                pids=pids or [],
            )
        )
        report["seed"] = seed
        if json_path is not None:
            json_path.write_text(json.dumps(report, indent=2) + "\n")
        return report
    where = floor.machine()
    floors = []
    if floor_seconds > 0:
        print(f"  the floor: {sessions} sockets for {floor_seconds:g} s ...", file=sys.stderr)
        floors.append(floor.run(sockets=sessions, seconds=floor_seconds, pin=pin))
    folder = Path(tempfile.mkdtemp(prefix="insitu-bench-"))
    database = folder / "bench.db"
    metrics_token = secrets.token_urlsafe(32)
    env = server_env(f"sqlite+aiosqlite:///{database}", metrics_token=metrics_token)
    made = subprocess.run(
        [sys.executable, "-m", "app.cli", "device", "add", "--name", "bench"],
        env={**os.environ, **env},
        capture_output=True,
        text=True,
        check=True,
    )
    # One sensor per treadmill: a sensor serves one live session at a time (issue 17).
    tokens = [made.stdout.strip().splitlines()[-1]]
    tokens += asyncio.run(enrol.sensors(env["APP_DATABASE_URL"], sessions - 1))
    server, url = process.serve(env, wait_s=180)  # a loaded machine starts slowly
    # The server on one core, this client on the others: the client's bursts of decoding never
    # take the server's core, so the figures are the server's (issue 24).
    cpus = os.sched_getaffinity(0)
    pinned = pin and len(cpus) >= 2
    if pinned:
        process.pin(server.pid, {min(cpus)})
        os.sched_setaffinity(0, cpus - {min(cpus)})
    try:
        token, people = enrol.people(url, sessions=sessions, seed=seed)
        print(f"  {sessions} sessions for {seconds:g} s ...", file=sys.stderr, flush=True)
        report = asyncio.run(
            _drive(
                [url],
                token=token,
                device_auths=[{"device_token": t} for t in tokens],
                people=people,
                seconds=seconds,
                seed=seed,
                pids=[server.pid],
                metrics_token=metrics_token,
            )
        )
    finally:
        process.stop(server)
        os.sched_setaffinity(0, cpus)
    if floor_seconds > 0:
        print(f"  the floor again for {floor_seconds:g} s ...", file=sys.stderr)
        floors.append(floor.run(sockets=sessions, seconds=floor_seconds, pin=pin))
    report["pinned"] = pinned
    report["learner"] = _decision_ms(database)
    report["seed"] = seed
    report = floor.judged(report, floors)
    report["machine"] = {**where, "load_1min_after": round(os.getloadavg()[0], 2)}
    if json_path is not None:
        json_path.write_text(json.dumps(report, indent=2) + "\n")
    return report


def verdict(report: dict[str, Any]) -> str:
    """The p99s beside the floor, in a line each (what `insitu bench` prints last)."""
    base = report.get("floor", {}).get("p99_ms")
    lines = [f"  floor p99 {base} ms (the lower of {len(report.get('floor', {}).get('runs', []))})"]
    for key, name in (("tick_to_tablet_ms", "tick"), ("suggestion_to_tablet_ms", "suggestion")):
        times = report.get("p99_of_floor", {}).get(key)
        shown = "no floor" if times is None else f"{times:g}x the floor"
        lines.append(f"  {name} -> tablet p99 {report[key]['p99']} ms = {shown}")
    return "\n".join(lines)
