"""Runtime over Zenoh against in process, and the raw Zenoh round trip as the floor.

For each repeat, runs ``coop run --transport inproc`` then ``coop run --transport zenoh``
(lockstep) on the same scenario, as separate commands, and reads their metrics.json: the
wall time of the whole command (start-up included) and of the control loop alone, and the
plant's state-to-torque latency percentiles. Then a ping-pong of a 48-byte payload between
this process and a child process over tcp/127.0.0.1, Python callbacks on both sides: the
round-trip floor one control step over the bus cannot beat. Figures are medians over repeats.

Run: ``/work/venv/bin/python benchmarks/bench_runtime.py`` (short scenario, 3 repeats, about
1 min on 2 cores) or ``... --scenario paper --repeats 1`` (about 4 min).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import queue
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
    cmd = [sys.executable, "-m", "coop.cli", "run", "--scenario", scenario, "--transport",
           transport, "--no-progress", "--out", str(out), *extra]
    start = time.perf_counter()
    done = subprocess.run(cmd, env=ENV, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"bench: {transport} run failed:\n{done.stderr[-2000:]}")
    m = json.loads((out / "metrics.json").read_text())
    m["command_wall_s"] = wall
    return m


def pong(port: int) -> None:
    """Child side of the ping-pong: echo every ping back."""
    from coop.zenoh_session import local_endpoint, make_config, open_session

    with open_session(make_config(connect=[local_endpoint(port)])) as s:
        pub = s.declare_publisher("bench/pong")
        sub = s.declare_subscriber("bench/ping", lambda sample: pub.put(sample.payload.to_bytes()))
        end = queue.SimpleQueue()
        stop = s.declare_subscriber("bench/stop", lambda sample: end.put(1))
        tok = s.liveliness().declare_token("bench/alive/pong")
        end.get(timeout=120)
        del sub, stop, tok


def ping(n: int = 5000) -> list[float]:
    """Round trips [s] of a 48-byte payload to a child process and back."""
    from coop.zenoh_session import free_port, local_endpoint, make_config, open_session

    port = free_port()
    with open_session(make_config(listen=[local_endpoint(port)])) as s:
        child = subprocess.Popen([sys.executable, __file__, "--pong", str(port)], env=ENV)
        inbox = queue.SimpleQueue()
        sub = s.declare_subscriber("bench/pong", lambda sample: inbox.put(time.perf_counter()))
        alive = queue.SimpleQueue()
        live = s.liveliness().declare_subscriber("bench/alive/pong", lambda smp: alive.put(1),
                                                 history=True)
        alive.get(timeout=30)
        pub = s.declare_publisher("bench/ping")
        payload = bytes(48)  # the size of a StateMsg with n = 3
        rtt = []
        for i in range(n + 200):
            t0 = time.perf_counter()
            pub.put(payload)
            t1 = inbox.get(timeout=5)
            if i >= 200:  # warm-up
                rtt.append(t1 - t0)
        s.put("bench/stop", b"")
        child.wait(timeout=10)
        del sub, live
    return rtt


def pct(values, q: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, round(q / 100 * (len(s) - 1)))]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="short", help="short (default) or paper")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--pong", type=int, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.pong:
        return pong(args.pong)

    rows = {"inproc": [], "zenoh": []}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            for transport in rows:  # alternated, so both see the same machine load
                rows[transport].append(run_once(args.scenario, transport, Path(tmp) / f"{transport}{i}"))
    rtt = ping()

    med = lambda xs: statistics.median(xs)  # noqa: E731
    print(f"scenario {args.scenario}, {args.repeats} repeats, medians; Python "
          f"{platform.python_version()}, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f} at the end")
    print("| transport | command wall [s] | loop wall [s] | RTF | latency p50 [µs] | p99 [µs] | max [µs] |")
    print("|---|---|---|---|---|---|---|")
    for transport, ms in rows.items():
        lat = [m.get("latency_us") for m in ms]
        cell = (lambda key: f"{med([x[key] for x in lat]):.0f}") if all(lat) else (lambda key: "-")
        print(f"| {transport} | {med([m['command_wall_s'] for m in ms]):.2f} | "
              f"{med([m['loop_wall_s'] for m in ms]):.2f} | {med([m['real_time_factor'] for m in ms]):.2f} | "
              f"{cell('p50')} | {cell('p99')} | {cell('max')} |")
    ratio_cmd = med([z["command_wall_s"] / i["command_wall_s"] for z, i in zip(rows["zenoh"], rows["inproc"])])
    ratio_loop = med([z["loop_wall_s"] / i["loop_wall_s"] for z, i in zip(rows["zenoh"], rows["inproc"])])
    steps = rows["zenoh"][0]["steps"]
    per_step = med([(z["loop_wall_s"] - i["loop_wall_s"]) / steps * 1e6
                    for z, i in zip(rows["zenoh"], rows["inproc"])])
    print(f"\nzenoh / inproc: command {ratio_cmd:.2f}, loop {ratio_loop:.2f}; "
          f"the bus adds {per_step:.0f} µs per control step")
    comp = {t: med([med([r['compute_us_p50'] for r in m['robots'].values()]) for m in ms])
            for t, ms in rows.items()}
    print(f"agent compute p50: inproc {comp['inproc']:.0f} µs, zenoh {comp['zenoh']:.0f} µs")
    print(f"raw Zenoh ping-pong, 48 B, {len(rtt)} round trips: p50 {pct(rtt, 50) * 1e6:.0f} µs, "
          f"p99 {pct(rtt, 99) * 1e6:.0f} µs, max {max(rtt) * 1e6:.0f} µs")


if __name__ == "__main__":
    main()
