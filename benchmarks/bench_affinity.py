"""Does pinning the roles to CPUs lower their CPU per step in real time? ``coop run`` with each
role's threads pinned, alternated with the unpinned run.

    .venv/bin/python benchmarks/bench_affinity.py --pairs 3            # short, real time, 1 kHz
    .venv/bin/python benchmarks/bench_affinity.py --layout one --scenario paper

Layouts: ``none`` (the scheduler's choice, what ``coop run`` does), ``one`` (every role on CPU
0: no cross-CPU wake-up), ``split`` (the plant on CPU 0, the agents and the dashboard on CPU
1: the plant's caches kept warm). Every thread of a role is pinned as soon as its process
appears (``os.sched_setaffinity`` on each of ``/proc/PID/task``; threads started later
inherit it). Each run prints misses, latency and metrics.json's "cpu_us_per_step".
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from benchmarks import procfs  # noqa: E402

LAYOUTS = {"none": None, "one": {"plant": {0}, "agent": {0}, "dashboard": {0}}}
LAYOUTS["split"] = {"plant": {0}, "agent": {1}, "dashboard": {1}}


def _role_pids(run_pid: int) -> dict[int, str]:
    """The launcher's children, by role (``coop.cli plant|agent|dashboard``)."""
    roles = {}
    for pid in procfs.children_of(run_pid):
        argv = procfs.cmdline(pid)
        if argv[2:3] == ["coop.cli"] and argv[3:4] and argv[3] in ("plant", "agent", "dashboard"):
            roles[pid] = argv[3]
    return roles


def _pin(pid: int, cpus: set[int]) -> None:
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            os.sched_setaffinity(int(task.name), cpus)
        except (ProcessLookupError, PermissionError):
            pass


def one_run(scenario: str, layout: str, robots: int) -> dict:
    cpus = LAYOUTS[layout]
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "coop.cli", "run", "--scenario", scenario, "--mode", "realtime"]
        cmd += ["--deadline", "0.0009", "--viewer", "none", "--no-progress", "--out", out]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        pinned: set[int] = set()
        deadline = time.monotonic() + 30
        while cpus and len(pinned) < robots + 2 and time.monotonic() < deadline and proc.poll() is None:
            for pid, role in _role_pids(proc.pid).items():
                if pid not in pinned:
                    _pin(pid, cpus[role])
                    pinned.add(pid)
            time.sleep(0.01)
        proc.wait()
        m = json.loads((Path(out) / "metrics.json").read_text())
    return {
        "layout": layout,
        "held": m["object_held"],
        "miss_pct": 100 * m["deadline_miss"]["ratio"],
        "latency_p50_us": m["latency_us"]["p50"],
        "latency_p99_us": m["latency_us"]["p99"],
        "cpu_us_per_step": {k: round(v) for k, v in m["cpu_us_per_step"].items()},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="short")
    ap.add_argument("--layout", choices=sorted(LAYOUTS), default="split")
    ap.add_argument("--pairs", type=int, default=3)
    args = ap.parse_args()
    from coop.scenario import load_scenario
    from coop.scenarios import resolve_scenario_path

    robots = len(load_scenario(resolve_scenario_path(args.scenario)).robot_names)
    print(f"{args.scenario}, real time 1 kHz, deadline 0.9 ms; load average {os.getloadavg()[0]:.2f}")
    print("| layout | held | misses | latency p50 / p99 [µs] | CPU µs/step | plant + agents |")
    print("|---|---|---|---|---|---|")
    for _ in range(args.pairs):
        for layout in (args.layout, "none"):
            r = one_run(args.scenario, layout, robots)
            cpu = r["cpu_us_per_step"]
            work = sum(v for k, v in cpu.items() if k != "dashboard")
            print(
                f"| {layout} | {r['held']} | {r['miss_pct']:.2f} % | {r['latency_p50_us']:.0f} / "
                f"{r['latency_p99_us']:.0f} | {', '.join(f'{k} {v}' for k, v in cpu.items())} | {work} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
