"""Lockstep step time over Zenoh with 2, 3 and 4 agents, side by side.

    .venv/bin/python benchmarks/bench_scaling.py --rounds 3

Scenarios: ``short`` (2 agents), ``three_short`` (3) and ``four_short`` (4), each 6000 steps of
1 ms with the same phases. Each round runs the three in a rotated order (2-3-4, 3-4-2, 4-2-3),
so that load from other work hits every size alike; the figure is the plant's ``loop_wall_s``
from metrics.json divided by the steps, median over the rounds, and its ratio to the 2-agent
median. ``coop run --no-dashboard`` (the dashboard is a constant cost, measured apart in
bench_dashboard.py). Also per size: the agents' compute per step (p50 of compute_us_p50 over
the robots), the state-to-torque latency p50 and the same scenario in process for comparison.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SIZES = {2: "short", 3: "three_short", 4: "four_short"}


def one_run(scenario: str, out: Path, transport: str) -> dict:
    cmd = [
        sys.executable,
        "-m",
        "coop.cli",
        "run",
        "--scenario",
        scenario,
        "--out",
        str(out),
        "--no-progress",
        "--transport",
        transport,
        "--no-dashboard",  # over Zenoh: no dashboard process; in process: no recording.rrd after the loop
    ]
    subprocess.run(cmd, check=True, capture_output=True, env={**os.environ, "PYTHONPATH": str(REPO)})
    m = json.loads((out / "metrics.json").read_text())
    return {
        "step_us": 1e6 * m["loop_wall_s"] / m["steps"],
        "held": m["object_held"],
        "compute_us": statistics.median(r["compute_us_p50"] for r in m["robots"].values()),
        "latency_us": (m.get("latency_us") or {}).get("p50"),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    sizes = list(SIZES)
    res: dict[tuple[int, str], list[dict]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(a.rounds):
            order = sizes[i % len(sizes) :] + sizes[: i % len(sizes)]
            for n in order:
                for transport in ("zenoh", "inproc"):
                    r = one_run(SIZES[n], Path(tmp) / f"{i}-{n}-{transport}", transport)
                    res.setdefault((n, transport), []).append(r)
                    print(f"round {i} agents={n} {transport}: {r}", flush=True)
    med = {key: statistics.median(r["step_us"] for r in v) for key, v in res.items()}
    print(
        "\n| agents | scenario | Zenoh step [us] (median) | ratio to 2 | in process step [us] | "
        "ratio to 2 | agent compute p50 [us] | latency p50 [us] | held |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for n in sizes:
        z, p = res[n, "zenoh"], res[n, "inproc"]
        print(
            f"| {n} | {SIZES[n]} | {med[n, 'zenoh']:.0f} | {med[n, 'zenoh'] / med[2, 'zenoh']:.2f} | "
            f"{med[n, 'inproc']:.0f} | {med[n, 'inproc'] / med[2, 'inproc']:.2f} | "
            f"{statistics.median(r['compute_us'] for r in z):.0f} | "
            f"{statistics.median(r['latency_us'] for r in z):.0f} | {all(r['held'] for r in z + p)} |"
        )


if __name__ == "__main__":
    main()
