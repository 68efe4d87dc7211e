"""CPU time of each role of one `coop run`, thread by thread (Linux /proc accounting).

    .venv/bin/python benchmarks/bench_cpu.py --scenario short
    .venv/bin/python benchmarks/bench_cpu.py --scenario paper -- --mode realtime --deadline 0.0009

Runs ``coop run --viewer none`` (plus any arguments after ``--``) and samples every role's
threads in /proc every 0.25 s; prints, per role, the CPU seconds (user + system) of its main
thread, of Zenoh's runtime threads (tx-N, app-N, rx-N, acc-N) and of its other threads, at
their last sample, and per control step: on 2 cores a lockstep step cannot take less wall time
than the CPU all roles need for it, halved. The figures include start-up (imports, the agents'
tables); compare runs of the same scenario side by side.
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

TICK_S = 1.0 / os.sysconf("SC_CLK_TCK")
ROLE = re.compile(r"coop\.cli (plant|dashboard|agent)")


def _threads(pid: str):
    """(thread id, name, CPU seconds) of every thread of process ``pid``."""
    for tid in os.listdir(f"/proc/{pid}/task"):
        stat = Path(f"/proc/{pid}/task/{tid}/stat").read_text()
        name = stat[stat.index("(") + 1 : stat.rindex(")")]
        fields = stat[stat.rindex(")") + 2 :].split()
        yield tid, name, (int(fields[11]) + int(fields[12])) * TICK_S  # utime + stime


def sample(last: dict) -> None:
    """Record the CPU time of every thread of every coop role now running."""
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().decode().replace("\0", " ")
            m = ROLE.search(cmd)
            if not m:
                continue
            role = m.group(1)
            if role == "agent":
                robot = re.search(r"--robot (\S+)", cmd)
                role += f" {robot.group(1) if robot else '?'}"
            for tid, name, cpu in _threads(pid):
                kind = "main" if tid == pid else re.sub(r"-\d+$", "", name)
                last[(role, tid, kind)] = cpu
        except (OSError, ValueError):
            continue  # the process ended between listing and reading


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="short")
    parser.add_argument("--by-thread", action="store_true", help="name every thread kind, not only Zenoh's")
    parser.add_argument("extra", nargs="*", help="more `coop run` arguments, after --")
    args = parser.parse_args()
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


if __name__ == "__main__":
    main()
