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
import json
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from benchmarks import freezer, roles  # noqa: E402


def stall(pid: int, stop_s: float, every_s: float, first_s: float, done: threading.Event, log: list):
    """Stop ``pid`` for ``stop_s`` every ``every_s`` [s], the first time ``first_s`` from now,
    from this thread at SCHED_FIFO :data:`benchmarks.freezer.FREEZER_PRIORITY`."""
    freezer.raise_this_thread()
    next_at = time.monotonic() + first_s
    while not done.wait(max(0.0, next_at - time.monotonic())):
        try:
            log.append(freezer.stop_for(pid, stop_s))
        except ProcessLookupError:
            return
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
        try:
            pid = roles.role_pid(args.role, proc.pid)
            roles.wait_for_first_truth(roles.role_pid("plant", proc.pid))
        except roles.RunEnded as exc:
            raise SystemExit(f"bench_stall: {exc}: {proc.communicate()[1][-2000:]}") from None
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
