"""One real-time `coop run` whose plant or agent the host stalls: SIGSTOP, then SIGCONT.

    .venv/bin/python benchmarks/bench_stall.py --role plant --stop-ms 100 --every-s 5
    .venv/bin/python benchmarks/bench_stall.py --role a255 --stop-ms 100 --every-s 5 -- --plant-slip catch-up

Runs ``coop run --mode realtime --deadline 0.0009 --viewer none`` (plus any arguments after
``--``) and, from ``--first-s`` after the plant's first truth on, stops that role's process
for ``--stop-ms`` every ``--every-s`` seconds of wall time: what a shared host does to a
process it deschedules. Prints
the figures of metrics.json that a stall moves (held, force and tracking RMS and max, misses,
slips, real-time factor) as one JSON line, for a table or a test to read.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from bus_schema import keys
from coop.runtime.session import make_config, open_session


def _alive(pid: int) -> bool:
    return Path(f"/proc/{pid}").exists()


def role_pid(role: str, parent: int) -> int:
    """The pid of the launcher's child that runs ``role`` ("plant", or an agent's robot name),
    looked for as long as the launcher ``parent`` lives (a fixed 60 s was overrun on a host
    beside another run, 2026-12-24)."""
    pattern = re.compile(r"coop\.cli plant " if role == "plant" else rf"coop\.cli agent .*--robot {role}\b")
    while _alive(parent):
        for pid in filter(str.isdigit, os.listdir("/proc")):
            try:
                stat = Path(f"/proc/{pid}/stat").read_text()
                ppid = int(stat[stat.rindex(")") + 2 :].split()[1])
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
            except (OSError, ValueError):
                continue
            if ppid == parent and pattern.search(cmd):
                return int(pid)
        time.sleep(0.05)
    raise SystemExit(f"bench_stall: the launcher ended before it started a {role} process")


def wait_for_first_truth(plant_pid: int) -> None:
    """Block until the plant of ``plant_pid`` publishes its first truth: its loop is running
    (its --run and --listen are read off its command line); tried for as long as it lives."""
    from coop.errors import CoopError

    argv = Path(f"/proc/{plant_pid}/cmdline").read_bytes().decode().split("\0")
    run, endpoint = argv[argv.index("--run") + 1], argv[argv.index("--listen") + 1]
    seen = threading.Event()
    with contextlib.ExitStack() as scope:
        while True:
            try:
                # open_session is a context manager: the connection is tried on entering it.
                session = scope.enter_context(
                    open_session(make_config(None, connect=[endpoint], connect_timeout_s=1.0))
                )
                break
            except CoopError:
                if not _alive(plant_pid):
                    raise SystemExit("bench_stall: the plant ended before it listened") from None
        sub = session.declare_subscriber(keys.truth(run), lambda sample: seen.set())
        while not seen.wait(0.1):
            if not _alive(plant_pid):
                raise SystemExit("bench_stall: the plant ended before its first truth")
        del sub


#: SCHED_FIFO priority of the thread that stops and resumes the role: above the 20 that `coop run`
#: gives its roles and the 40 the tests give theirs (tests.processes.REALTIME_TEST_PRIORITY), so
#: that another real-time run beside it cannot lengthen a stall (at normal priority, beside a
#: paper run at SCHED_FIFO 20, the 100 ms stalls lasted 185 ms on average, 2026-12-24).
STALL_RT_PRIORITY = 50


def stall(pid: int, stop_s: float, every_s: float, first_s: float, done: threading.Event, log: list):
    """Stop ``pid`` for ``stop_s`` every ``every_s`` [s], the first time ``first_s`` from now."""
    with contextlib.suppress(AttributeError, PermissionError, OSError):  # then as scheduled
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(STALL_RT_PRIORITY))  # this thread
    next_at = time.monotonic() + first_s
    while not done.wait(max(0.0, next_at - time.monotonic())):
        try:
            os.kill(pid, signal.SIGSTOP)
            start = time.monotonic()
            time.sleep(stop_s)
            os.kill(pid, signal.SIGCONT)
        except ProcessLookupError:
            return
        log.append(time.monotonic() - start)
        next_at += every_s


def summary(m: dict, stalls: list) -> dict:
    robots = m["robots"]
    return {
        "held": m["object_held"],
        "stalls": len(stalls),
        "stall_ms_mean": 1e3 * sum(stalls) / len(stalls) if stalls else None,
        "stall_ms_max": 1e3 * max(stalls) if stalls else None,
        "force_rms_N": {r: round(v["force_rms_err_N"], 4) for r, v in robots.items()},
        "force_max_N": {r: round(v["force_max_err_N"], 3) for r, v in robots.items()},
        "track_rms_mm": {r: round(v["track_rms_mm"], 4) for r, v in robots.items()},
        "track_max_mm": {r: round(v["track_max_mm"], 3) for r, v in robots.items()},
        "miss_ratio": m.get("deadline_miss", {}).get("ratio"),
        "plant_slip": m.get("plant_slip"),
        "real_time_factor": round(m["real_time_factor"], 4),
        "cpu_us_per_step": m.get("cpu_us_per_step"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--role", default="plant", help="plant, or the robot whose agent to stall")
    parser.add_argument("--scenario", default="paper")
    parser.add_argument("--stop-ms", type=float, default=100.0)
    parser.add_argument("--every-s", type=float, default=5.0)
    parser.add_argument("--first-s", type=float, default=1.0, help="first stall, after the first truth [s]")
    parser.add_argument("--out", help="keep the run directory here")
    parser.add_argument("extra", nargs="*", help="more `coop run` arguments, after --")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out) if args.out else Path(tmp)
        cmd = [sys.executable, "-m", "coop.cli", "run", "--scenario", args.scenario, "--mode", "realtime"]
        cmd += ["--deadline", "0.0009", "--viewer", "none", "--no-progress", "--out", str(out), *args.extra]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        done, log = threading.Event(), []
        pid = role_pid(args.role, proc.pid)
        wait_for_first_truth(role_pid("plant", proc.pid))
        worker = threading.Thread(
            target=stall, args=(pid, args.stop_ms / 1e3, args.every_s, args.first_s, done, log), daemon=True
        )
        worker.start()
        _, err = proc.communicate()
        done.set()
        worker.join()
        if proc.returncode != 0:
            raise SystemExit(f"bench_stall: coop run failed ({proc.returncode}): {err[-2000:]}")
        m = json.loads((out / "metrics.json").read_text())
    print(json.dumps(summary(m, log)))


if __name__ == "__main__":
    main()
