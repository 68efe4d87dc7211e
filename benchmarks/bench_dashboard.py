"""Lockstep wall time of `coop run` over Zenoh with and without the dashboard, side by side.

    .venv/bin/python benchmarks/bench_dashboard.py --scenario short --pairs 5

Runs alternate (with, without, with, ...) so that load from other work hits both alike.
The figure is the plant's "loop_wall_s" from metrics.json (the lockstep loop only, not the
start-up), median over the pairs; also the recording's size and the dashboard's counters.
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


def one_run(scenario: str, out: Path, dashboard: bool) -> dict:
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
    ]
    cmd += ["--viewer", "none"] if dashboard else ["--no-dashboard"]
    subprocess.run(cmd, check=True, capture_output=True, env={**os.environ, "PYTHONPATH": str(REPO)})
    m = json.loads((out / "metrics.json").read_text())
    d = json.loads((out / "dashboard.json").read_text()) if dashboard else {}
    rrd = out / "recording.rrd"
    return {
        "loop_wall_s": m["loop_wall_s"],
        "rrd_bytes": rrd.stat().st_size if rrd.exists() else 0,
        "dropped": m.get("dashboard_dropped"),
        "worker_busy_s": d.get("worker_busy_s"),
        "dashboard_cpu_s": d.get("cpu_s"),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="short")
    ap.add_argument("--pairs", type=int, default=5)
    a = ap.parse_args()
    res = {True: [], False: []}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(a.pairs):
            for dash in (True, False):
                r = one_run(a.scenario, Path(tmp) / f"{i}-{dash}", dash)
                res[dash].append(r)
                print(f"pair {i} dashboard={dash}: {r}", flush=True)
    w = {k: [r["loop_wall_s"] for r in v] for k, v in res.items()}
    med_on, med_off = statistics.median(w[True]), statistics.median(w[False])
    print(f"with dashboard: median {med_on:.2f} s (min {min(w[True]):.2f}, max {max(w[True]):.2f})")
    print(f"without:        median {med_off:.2f} s (min {min(w[False]):.2f}, max {max(w[False]):.2f})")
    print(
        f"ratio {med_on / med_off:.3f}; "
        f"rrd {statistics.median(r['rrd_bytes'] for r in res[True]) / 1e6:.2f} MB; "
        f"dropped {[r['dropped'] for r in res[True]]}; worker busy "
        f"{statistics.median(r['worker_busy_s'] for r in res[True]):.2f} s, dashboard CPU "
        f"{statistics.median(r['dashboard_cpu_s'] for r in res[True]):.2f} s"
    )


if __name__ == "__main__":
    main()
