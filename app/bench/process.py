"""A real `insitu serve` process for benchmarks and crash tests, and what /proc says about it."""

from __future__ import annotations

import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def rss_mb(pid: int) -> float:
    """Resident memory of a process, in MiB."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return 0.0


def cpu_s(pid: int) -> float:
    """User and system CPU time a process has used, in seconds."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def pin(pid: int, cpus: set[int]) -> None:
    """Every thread of a process (and the threads it starts later) on these CPUs."""
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            os.sched_setaffinity(int(task.name), cpus)
        except ProcessLookupError:  # a thread that just ended
            continue


def serve(
    env: dict[str, str],
    *,
    wait_s: float = 60.0,
    host: str = "127.0.0.1",
    port: int | None = None,
    command: list[str] | None = None,
    cwd: Path | None = None,
) -> tuple[subprocess.Popen[bytes], str]:
    """Start `insitu serve` on `host` and a free port (or this one) with these variables; return
    it and its URL once /healthz answers (or raise with what it wrote to stderr). `command`:
    another `insitu` than this interpreter's `-m app.cli` (an installed wheel's), run in `cwd`."""
    port = port or free_port()
    program = command or [sys.executable, "-m", "app.cli"]
    # A file, not a pipe: a server that logs every request would fill a pipe nobody reads and
    # stall on it. The child keeps the file open; this process only reads it if it fails.
    descriptor, log = tempfile.mkstemp(prefix="insitu-serve-", suffix=".log")
    with os.fdopen(descriptor, "wb") as handle:
        process = subprocess.Popen(
            [*program, "serve", "--host", host, "--port", str(port)],
            env={**os.environ, **env},
            cwd=cwd,
            stdout=subprocess.DEVNULL,
            stderr=handle,
        )
    base = f"http://{host}:{port}"
    deadline = time.monotonic() + wait_s
    while True:
        try:
            if httpx.get(f"{base}/healthz", timeout=1).status_code == 200:
                return process, base
        except httpx.HTTPError:
            pass
        if process.poll() is not None or time.monotonic() > deadline:
            process.kill()
            why = Path(log).read_text(errors="replace")
            raise RuntimeError(f"insitu serve did not come up: {why[-2000:]}")
        time.sleep(0.2)


def stop(process: subprocess.Popen[bytes]) -> None:
    process.terminate()
    process.wait(timeout=30)


def percentiles(samples: list[float]) -> dict[str, float | int | None]:
    if not samples:
        return {"p50": None, "p99": None, "count": 0}
    ordered = sorted(samples)
    p99 = ordered[min(len(ordered) - 1, round(0.99 * (len(ordered) - 1)))]
    return {
        "p50": round(statistics.median(ordered), 2),
        "p99": round(p99, 2),
        "count": len(ordered),
    }
