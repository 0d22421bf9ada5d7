"""The `insitu` command: serve, staff, device, sensor, simulate, replay, tutor, companion, bench."""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from app import cli_accounts as accounts
from app import cli_bench as bench
from app import cli_research as research
from app import cli_simulations as simulations
from app.db import create_engine, create_sessionmaker
from app.kit.roles import DeviceKind, Role
from app.learning import registry
from app.learning.registry import DEFAULT as DEFAULT_CLASSIFIER
from app.settings import Settings, get_settings


def learner_name(name: str) -> str:
    """`--learner`: a shipped learner or an installed plug-in's (`insitu.learners`)."""
    try:
        return registry.check_name(name)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def serve(args: argparse.Namespace) -> int:
    import uvicorn

    from app.main import create_app
    from app.realtime.protocol import MAX_MESSAGE_BYTES
    from app.web import keepalive, security

    settings = get_settings()
    host = args.host or settings.host
    port = args.port or settings.port
    from app.kit import logs
    from app.startup import prepare

    seeded = asyncio.run(prepare(settings))
    if seeded is not None:
        print(
            f"seeded an empty database: {seeded.runs} programme runs, "
            f"{seeded.participants} demo participants, {seeded.staff} demo staff"
        )
    demo = settings.environment == "development" and settings.seed_demo_data
    demo_hint = "   (demo: instructor@insitu.local / instructor-demo)" if demo else ""
    shown = "localhost" if host in ("0.0.0.0", "127.0.0.1", "::") else host
    base = f"http://{shown}:{port}"
    print(
        "\ninsitu is starting\n"
        f"  tablet     {base}/teach{demo_hint}\n"
        f"  kiosk      {base}/kiosk\n"
        f"  puzzles    {base}/nonogram   (the nonogram tutor)\n"
        f"  companion  {base}/companion  (photos, videos and music)\n"
        f"  research   {base}/research   (researcher@insitu.local in development)\n"
        f"  robot      {base}/robot\n"
        f"  health     {base}/healthz\n"
        f"  programme  {base}/api/programme\n"
        f"  API docs   {base}/docs\n"
        f"  answers to {', '.join(settings.web.allowed_hosts)}   (APP_WEB__ALLOWED_HOSTS)\n",
        flush=True,
    )
    settings.web.allowed_hosts.extend(security.bound_names(host, settings.web.allowed_hosts))
    log_config = logs.configure(fmt=settings.log_format, level=settings.log_level)
    uvicorn.run(
        create_app(settings, freeze_startup=True),
        log_config=log_config,
        host=host,
        port=port,
        log_level="info",
        # uvicorn buffers up to 16 MiB per frame by default; the protocol refuses more than
        # this anyway, so a bigger frame closes the socket (1009) before it is held in memory
        ws_max_size=MAX_MESSAGE_BYTES,
        # The events are small JSON frames on a LAN: compressing each one cost 6% of the server's
        # CPU under 100 sessions (py-spy, issue 24) and a little latency on every frame.
        ws_per_message_deflate=False,
        # uvicorn's websockets protocol, whose keepalive waits for a client still taking data
        ws=keepalive.PatientWebSockets,
        **proxy(settings),
    )
    return 0


def proxy(settings: Settings) -> dict[str, Any]:
    """uvicorn's options for forwarded headers: believed only from the configured proxies
    (uvicorn alone would believe 127.0.0.1, i.e. anyone on this machine)."""
    trusted = settings.forwarded_allow_ips.strip()
    if not trusted:
        return {"proxy_headers": False}
    return {"proxy_headers": True, "forwarded_allow_ips": trusted}


def sensor(args: argparse.Namespace) -> int:
    import httpx

    from app.sensors import devices

    async def run() -> None:
        poster = devices.Poster(args.url, args.session, args.token)
        if args.kind in devices.CHARACTERISTICS:
            characteristic, decode = devices.CHARACTERISTICS[args.kind]
            await devices.bluetooth(args.address, characteristic, decode, poster.send)
        elif args.kind == "openface":
            await devices.follow_openface(Path(args.csv), poster.send)
        else:
            async with httpx.AsyncClient(base_url=args.url) as http:
                answer = await http.get(f"/api/programme/{args.week}/{args.run}")
                answer.raise_for_status()
            segments = [(s["kind"], s["seconds"]) for s in answer.json()["segments"]]
            await devices.simulated(
                poster.send, segments=segments, resting_heart_rate=args.resting, seed=args.seed
            )
        print(f"sent {poster.sent} readings, {poster.refused} refused")

    if args.kind in devices.CHARACTERISTICS and not args.address:
        print("insitu sensor: --address is needed for a Bluetooth device", file=sys.stderr)
        return 2
    if args.kind == "openface" and not args.csv:
        print("insitu sensor openface: --csv is needed", file=sys.stderr)
        return 2
    with contextlib.suppress(KeyboardInterrupt):  # Ctrl-C is how a device process stops
        asyncio.run(run())
    return 0


def replay(args: argparse.Namespace) -> int:

    from app.research import replay as replays

    url = args.database or get_settings().database_url
    without = [f for f in (args.without or "").split(",") if f]

    async def load() -> list[replays.Logged]:
        engine = create_engine(url)
        try:
            async with create_sessionmaker(engine)() as db:
                return await replays.logged_decisions(db, participant=args.participant)
        finally:
            await engine.dispose()

    def progress(done: int, total: int) -> None:
        width = 30
        filled = width * done // max(total, 1)
        bar = "#" * filled + "." * (width - filled)
        print(f"\r  [{bar}] {done}/{total} decisions", end="", file=sys.stderr, flush=True)

    decisions = asyncio.run(load())
    try:
        report = replays.replay(
            decisions, classifier=args.learner, without=without, progress=progress
        )
    except ValueError as error:
        print(f"\ninsitu replay: {error}", file=sys.stderr)
        return 2
    print(file=sys.stderr)
    return simulations.write_report(report, args.json)


def parser() -> argparse.ArgumentParser:
    root = argparse.ArgumentParser(prog="insitu", description=__doc__)
    commands = root.add_subparsers(dest="command", required=True)

    p = commands.add_parser("serve", help="migrate, seed an empty database, and start the server")
    p.add_argument("--host", help="address to listen on (default: APP_HOST or 127.0.0.1)")
    p.add_argument("--port", type=int, help="port to listen on (default: APP_PORT or 8000)")
    p.set_defaults(run=serve)

    staff_cmd = commands.add_parser("staff", help="manage staff accounts")
    staff_sub = staff_cmd.add_subparsers(dest="staff_command", required=True)
    p = staff_sub.add_parser("add", help="create a staff account")
    p.add_argument("--role", required=True, choices=[r.value for r in Role])
    p.add_argument("--email", required=True)
    p.add_argument("--password", help="omit to be asked for it without echo")
    p.set_defaults(run=accounts.staff_add)
    p = staff_sub.add_parser("remove", help="delete a staff account; its tokens end")
    p.add_argument("--email", required=True)
    p.set_defaults(run=accounts.staff_change)
    p = staff_sub.add_parser("role", help="change an account's role; its tokens end")
    p.add_argument("--email", required=True)
    p.add_argument("--role", required=True, choices=[r.value for r in Role])
    p.set_defaults(run=accounts.staff_change)

    device_cmd = commands.add_parser("device", help="sensor devices and their tokens")
    device_sub = device_cmd.add_subparsers(dest="device_command", required=True)
    p = device_sub.add_parser("add", help="register a device and print its token")
    p.add_argument("--name", required=True)
    p.add_argument(
        "--role",
        choices=[kind.value for kind in DeviceKind],
        default=DeviceKind.SENSOR.value,
        help="sensor (posts readings), kiosk (a participant's screen) or robot (an adapter)",
    )
    p.set_defaults(run=accounts.device_add)
    p = device_sub.add_parser("revoke", help="delete a device; its token ends, its sockets close")
    p.add_argument("--name", required=True)
    p.set_defaults(run=accounts.device_revoke)

    p = commands.add_parser("sensor", help="run a device process that posts readings")
    p.add_argument("kind", choices=["heart-rate", "treadmill", "openface", "simulated"])
    p.add_argument("--url", default="http://127.0.0.1:8000", help="the insitu server")
    p.add_argument("--session", type=int, required=True, help="the live session's id")
    p.add_argument("--token", required=True, help="the device token (insitu device add)")
    p.add_argument("--address", help="Bluetooth address of the strap or treadmill")
    p.add_argument("--csv", help="the CSV OpenFace is writing (FeatureExtraction -aus)")
    p.add_argument("--week", type=int, default=1, help="simulated: the programme run to follow")
    p.add_argument("--run", type=int, default=1)
    p.add_argument("--resting", type=float, default=65, help="simulated: resting heart rate")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(run=sensor)

    p = commands.add_parser("simulate", help="whole sessions on the simulated clock, headless")
    p.add_argument("--participants", type=int, help="default 3 (paper protocol: 6)")
    p.add_argument(
        "--sessions", type=int, help="supervised sessions per participant (default 3; paper: 5)"
    )
    p.add_argument(
        "--autonomous",
        type=int,
        help="then this many autonomous sessions each (default 0; paper: 4)",
    )
    p.add_argument(
        "--protocol",
        choices=["default", "paper"],
        default="default",
        help="paper: Table IV of paper 000, heuristic and supervised sessions alternating, then "
        "supervised, then alone with the heuristic once between",
    )
    p.add_argument(
        "--population",
        type=int,
        help="this many drawn instructors (instead of --expert), each against the expert in the "
        "learner's seat: the spread of precision, recall, rate and acceptance",
    )
    p.add_argument("--population-seed", type=int, default=1, help="which population to draw")
    p.add_argument(
        "--reuse-seat",
        action="store_true",
        help="--population: read back a seat OUT already holds from a run with the same options",
    )
    p.add_argument(
        "--jobs", type=int, default=1, help="--population, --compare: runs at once (processes)"
    )
    p.add_argument(
        "--condition",
        choices=["supervised", "autonomous", "heuristic"],
        default="supervised",
        help="of the first sessions",
    )
    p.add_argument("--expert", default="coach", help="a policy in seeds/experts/ (coach, ...)")
    p.add_argument(
        "--learner",
        type=learner_name,
        default=DEFAULT_CLASSIFIER,
        help="knn, mlp, timing, tree (default) or an installed plug-in's",
    )
    p.add_argument(
        "--compare",
        help="learners to run side by side on the same people, expert and seeds, e.g. "
        "knn,mlp,timing (`expert`: the simulated expert in the learner's seat, the ceiling): "
        "one table (and OUT/compare.md, OUT/<learner>/summary.json)",
    )
    p.add_argument("--min-interval", type=float, help="seconds between suggestions (default 10)")
    p.add_argument("--no-rate-cap", action="store_true", help="no minimum interval at all")
    p.add_argument(
        "--without", help="state features the learner leaves out, e.g. lip_pull,mouth_open"
    )
    p.add_argument("--plots", action="store_true", help="also write acceptance.png and more")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="var/simulation")
    p.set_defaults(run=simulations.simulate)

    tutor_cmd = commands.add_parser("tutor", help="the nonogram tutor of paper 001")
    tutor_sub = tutor_cmd.add_subparsers(dest="tutor_command", required=True)
    p = tutor_sub.add_parser(
        "simulate",
        help="the tutor's policies against random selection and an oracle, one solver per seed",
    )
    p.add_argument("--seeds", type=int, default=200, help="simulated people (one seed each)")
    p.add_argument("--puzzles", type=int, default=7, help="interaction puzzles per person")
    p.add_argument("--level", choices=["easy", "medium", "hard"], default="medium")
    p.add_argument("--gamma", type=float, default=0.1, help="Exp3's")
    p.add_argument("--policy", choices=["thompson", "exp3"], default="thompson")
    p.add_argument("--compare", help="policies side by side, e.g. exp3,random,thompson")
    p.add_argument("--json", help="also write the report to this file")
    p.set_defaults(run=simulations.tutor_simulate)

    companion_cmd = commands.add_parser("companion", help="the activity companion of paper 002")
    companion_sub = companion_cmd.add_subparsers(dest="companion_command", required=True)
    p = companion_sub.add_parser(
        "simulate", help="C1, C2 and C3 over simulated users: RMSE and Spearman against the survey"
    )
    p.add_argument("--users", type=int, default=8, help="simulated users per condition")
    p.add_argument("--sessions", type=int, default=5, help="20-minute sessions per user")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", help="also write the report to this file")
    p.set_defaults(run=simulations.companion_simulate)
    research.add_commands(commands, companion_sub)

    p = commands.add_parser(
        "replay", help="another learner over the logged decisions, against the live one"
    )
    p.add_argument("--database", help="an SQLAlchemy URL (default: APP_DATABASE_URL)")
    p.add_argument(
        "--learner",
        type=learner_name,
        default=DEFAULT_CLASSIFIER,
        help="knn, mlp, timing, tree (default) or an installed plug-in's",
    )
    p.add_argument("--without", help="features to switch off, e.g. lip_pull,mouth_open")
    p.add_argument("--participant", help="only this participant's sessions (a code)")
    p.add_argument("--json", help="also write the report to this file")
    p.set_defaults(run=replay)

    bench.add_parser(commands)
    return root


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    code: int = args.run(args)
    return code


if __name__ == "__main__":
    raise SystemExit(main())
