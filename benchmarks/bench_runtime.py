"""Runtime over Zenoh against in process, and the raw Zenoh round trip as the floor.

For each repeat, runs ``coop run --transport inproc`` then ``coop run --transport zenoh``
(lockstep) on the same scenario, as separate commands, and reads their metrics.json: the
wall time of the whole command (start-up included) and of the control loop alone, and the
plant's state-to-torque latency percentiles. Between the runs, the bus's own floor: the bare
fan-out round trip of :mod:`bench_floor` (a router and one client per robot, 48 bytes, the
roles' own Zenoh settings), so that "the bus's cost per step", the Zenoh step minus the
in-process step, is set against a floor measured on the same machine in the same minutes.
Figures are medians over repeats; ratios are taken pair by pair.

Run: ``.venv/bin/python benchmarks/bench_runtime.py`` (short scenario, 3 repeats, about
1 min on 2 cores) or ``... --scenario paper --repeats 1`` (about 2 min); ``--realtime``
adds a real-time run of the scenario at its own period (deadline 0.9 ms).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # run from a checkout
ENV = {**os.environ, "PYTHONPATH": str(REPO)}


def run_once(scenario: str, transport: str, out: Path, extra=()) -> dict:
    """One `coop run`; its metrics.json plus the command's own wall time [s]."""
    cmd = [
        sys.executable,
        "-m",
        "coop.cli",
        "run",
        "--scenario",
        scenario,
        "--transport",
        transport,
        "--no-progress",
        "--out",
        str(out),
        *extra,
    ]
    if transport == "zenoh" and "--viewer" not in extra:
        cmd += ["--viewer", "none"]
    if transport == "inproc":  # the loop alone: no recording.rrd after it (written since 2026-12-24)
        cmd += ["--no-dashboard"]
    start = time.perf_counter()
    done = subprocess.run(cmd, env=ENV, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"bench: {transport} run failed:\n{done.stderr[-2000:]}")
    m = json.loads((out / "metrics.json").read_text())
    m["command_wall_s"] = wall
    return m


def pct(values, q: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, round(q / 100 * (len(s) - 1)))]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="short", help="short (default) or paper")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--realtime", action="store_true", help="also one real-time run")
    args = p.parse_args()

    sys.path.insert(0, str(REPO / "benchmarks"))
    import bench_floor

    rows = {"inproc": [], "zenoh": []}
    floors = []
    realtime = None
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            for transport in rows:  # alternated, so both see the same machine load
                rows[transport].append(run_once(args.scenario, transport, Path(tmp) / f"{transport}{i}"))
            floors.append(bench_floor.run_variant(3000, 2))
        if args.realtime:
            realtime = run_once(
                args.scenario,
                "zenoh",
                Path(tmp) / "rt",
                ["--mode", "realtime", "--deadline", "0.0009", "--viewer", "none"],
            )

    med = lambda xs: statistics.median(xs)  # noqa: E731
    print(
        f"scenario {args.scenario}, {args.repeats} repeats, medians; Python "
        f"{platform.python_version()}, {os.cpu_count()} cores, load average "
        f"{os.getloadavg()[0]:.2f} at the end"
    )
    print("| transport | command wall [s] | loop wall [s] | RTF | latency p50 [µs] | p99 [µs] | max [µs] |")
    print("|---|---|---|---|---|---|---|")
    for transport, ms in rows.items():
        lat = [m.get("latency_us") for m in ms]
        cell = (lambda key: f"{med([x[key] for x in lat]):.0f}") if all(lat) else (lambda key: "-")
        print(
            f"| {transport} | {med([m['command_wall_s'] for m in ms]):.2f} | "
            f"{med([m['loop_wall_s'] for m in ms]):.2f} | {med([m['real_time_factor'] for m in ms]):.2f} | "
            f"{cell('p50')} | {cell('p99')} | {cell('max')} |"
        )
    ratio_cmd = med(
        [z["command_wall_s"] / i["command_wall_s"] for z, i in zip(rows["zenoh"], rows["inproc"])]
    )
    ratio_loop = med([z["loop_wall_s"] / i["loop_wall_s"] for z, i in zip(rows["zenoh"], rows["inproc"])])
    steps = rows["zenoh"][0]["steps"]
    per_step = med(
        [(z["loop_wall_s"] - i["loop_wall_s"]) / steps * 1e6 for z, i in zip(rows["zenoh"], rows["inproc"])]
    )
    print(
        f"\nzenoh / inproc: command {ratio_cmd:.2f}, loop {ratio_loop:.2f}; "
        f"the bus adds {per_step:.0f} µs per control step"
    )
    comp = {
        t: med([med([r["compute_us_p50"] for r in m["robots"].values()]) for m in ms])
        for t, ms in rows.items()
    }
    print(f"agent compute p50: inproc {comp['inproc']:.0f} µs, zenoh {comp['zenoh']:.0f} µs")
    floor = med([f["p50"] for f in floors])
    print(
        f"bare fan-out floor (bench_floor, the roles' settings, 3000 rounds x {len(floors)}): "
        f"p50 {floor:.0f} µs, p99 {med([f['p99'] for f in floors]):.0f} µs"
    )
    ratios = [
        ((z["loop_wall_s"] - i["loop_wall_s"]) / steps * 1e6) / f["p50"]
        for z, i, f in zip(rows["zenoh"], rows["inproc"], floors)
    ]
    print(
        f"bus cost per step / floor p50, pair by pair: median {med(ratios):.2f} "
        f"({', '.join(f'{r:.2f}' for r in ratios)})"
    )
    if realtime is not None:
        d = realtime["deadline_miss"]
        lat = realtime["latency_us"]
        print(
            f"real time: deadline {d['deadline_s'] * 1e3:.2f} ms, misses {100 * d['ratio']:.2f} %, "
            f"latency p50 {lat['p50']:.0f} µs, p99 {lat['p99']:.0f} µs, object held "
            f"{realtime['object_held']}, dashboard lag {realtime.get('dashboard_lag_s')}"
        )


if __name__ == "__main__":
    main()
