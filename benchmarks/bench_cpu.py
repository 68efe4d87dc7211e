"""CPU time of each role of one `coop run`, thread by thread (Linux /proc accounting).

    .venv/bin/python benchmarks/bench_cpu.py --scenario short
    .venv/bin/python benchmarks/bench_cpu.py --scenario paper -- --mode realtime --deadline 0.0009
    .venv/bin/python benchmarks/bench_cpu.py --scenario paper --window 20 60 \
        -- --mode realtime --deadline 0.0009

Runs ``coop run --viewer none`` (plus any arguments after ``--``) and samples every role's
threads in /proc every 0.25 s; prints, per role, the CPU seconds (user + system) of its main
thread, of Zenoh's runtime threads (tx-N, app-N, rx-N, acc-N) and of its other threads, at
their last sample, and per control step: on 2 cores a lockstep step cannot take less wall time
than the CPU all roles need for it, halved. The figures include start-up (imports, the agents'
tables); compare runs of the same scenario side by side.

``--window T0 T1`` (real time): only the CPU between T0 and T1 seconds of wall time after the
plant's first truth, per millisecond of that window (one control period at 1 kHz), with the
kernel's share ("(sys)") apart: the anatomy of a step in the loop, start-up and end excluded.
metrics.json's "cpu_us_per_step" gives the same per role, over the whole loop.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from benchmarks import procfs  # noqa: E402
from benchmarks.roles import role_pid, wait_for_first_truth  # noqa: E402

TICK_S = 1.0 / os.sysconf("SC_CLK_TCK")
ROLE = re.compile(r"coop\.cli (plant|dashboard|agent)")


def _threads(pid: int):
    """(thread id, name, CPU seconds, of which system) of every thread of process ``pid``."""
    for tid in os.listdir(f"/proc/{pid}/task"):
        name, fields = procfs.stat_fields(pid, int(tid))
        yield int(tid), name, (int(fields[11]) + int(fields[12])) * TICK_S, int(fields[12]) * TICK_S


def sample(last: dict, sys_part: dict | None = None) -> None:
    """Record the CPU time of every thread of every coop role now running (and, if given,
    each thread's system time into ``sys_part``)."""
    for pid in procfs.pids():
        try:
            cmd = " ".join(procfs.cmdline(pid))
            m = ROLE.search(cmd)
            if not m:
                continue
            role = m.group(1)
            if role == "agent":
                robot = re.search(r"--robot (\S+)", cmd)
                role += f" {robot.group(1) if robot else '?'}"
            for tid, name, cpu, system in _threads(pid):
                kind = "main" if tid == pid else re.sub(r"-\d+$", "", name)
                last[(role, tid, kind)] = cpu
                if sys_part is not None:
                    sys_part[(role, tid, kind)] = system
        except (OSError, ValueError):
            continue  # the process ended between listing and reading


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="short")
    parser.add_argument("--by-thread", action="store_true", help="name every thread kind, not only Zenoh's")
    parser.add_argument("extra", nargs="*", help="more `coop run` arguments, after --")
    parser.add_argument("--window", nargs=2, type=float, metavar=("T0", "T1"), help="in the loop only")
    args = parser.parse_args()
    if args.window:
        return window(args)
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "coop.cli", "run", "--scenario", args.scenario, "--viewer", "none"]
        cmd += ["--no-progress", "--out", out, *args.extra]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        last: dict = {}
        while proc.poll() is None:
            sample(last)
            time.sleep(0.25)
        m = json.loads((Path(out) / "metrics.json").read_text())
    steps = m["steps"]
    per_role: dict = defaultdict(lambda: defaultdict(float))
    for (role, _, kind), cpu in last.items():
        named = args.by_thread or kind in ("main", "tx", "app", "rx", "acc")
        per_role[role][kind if named else "other"] += cpu
    print(f"{args.scenario}, {m['mode']}: {steps} steps, loop {m.get('loop_wall_s', m['wall_s']):.2f} s wall")
    total = 0.0
    for role in sorted(per_role):
        kinds = per_role[role]
        s = sum(kinds.values())
        total += s
        parts = ", ".join(f"{k} {v:.2f}" for k, v in sorted(kinds.items(), key=lambda kv: -kv[1]))
        print(f"  {role:12s} {s:6.2f} s CPU ({1e6 * s / steps:5.0f} us/step): {parts}")
    print(f"  all roles    {total:6.2f} s CPU ({1e6 * total / steps:5.0f} us/step)")


def window(args) -> None:
    """CPU per thread kind between T0 and T1 [s] after the plant's first truth, per ms."""
    t0, t1 = args.window
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "coop.cli", "run", "--scenario", args.scenario, "--viewer", "none"]
        cmd += ["--no-progress", "--out", out, *args.extra]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wait_for_first_truth(role_pid("plant", proc.pid))
        time.sleep(t0)
        a, a_sys, b, b_sys = {}, {}, {}, {}
        sample(a, a_sys)
        start = time.perf_counter()
        time.sleep(t1 - t0)
        sample(b, b_sys)
        ms = 1e3 * (time.perf_counter() - start)
        proc.wait()
    per_role: dict = defaultdict(lambda: defaultdict(float))
    for k, cpu in b.items():
        if k in a:
            per_role[k[0]][k[2]] += cpu - a[k]
            per_role[k[0]]["(sys)"] += b_sys[k] - a_sys[k]
    print(f"{args.scenario}: CPU per ms of wall time over {t0:g}-{t1:g} s after the first truth [µs]")
    total = 0.0
    for role in sorted(per_role):
        kinds = per_role[role]
        s = sum(v for k, v in kinds.items() if k != "(sys)")
        total += s
        ranked = sorted(kinds.items(), key=lambda kv: -kv[1])
        parts = ", ".join(f"{k} {1e6 * v / ms:.0f}" for k, v in ranked if v)
        print(f"  {role:12s} {1e6 * s / ms:5.0f}: {parts}")
    print(f"  all roles    {1e6 * total / ms:5.0f}")


if __name__ == "__main__":
    main()
