"""The real-time paper run N times in a row: does every run hold, and at what cost?

    .venv/bin/python benchmarks/bench_soak.py                 # 5 runs of the paper, 90 s each
    .venv/bin/python benchmarks/bench_soak.py --runs 10 --json soak.jsonl
    .venv/bin/python benchmarks/bench_soak.py --scenario short --runs 3 -- --no-dashboard

Each run is ``coop run --mode realtime --deadline 0.0009 --viewer none`` (the dashboard on,
no viewer), plus any arguments after ``--``. For each run it prints one row: deadline misses,
torque latency p99, force and tracking RMS of every robot, whether the object was held, the
plant's slips and every role's CPU per control step (metrics.json's "cpu_us_per_step"); then
how many held, and the median of each column. ``--json FILE`` also writes one JSON object a
run, with the whole rows.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def one_run(scenario: str, extra: list[str]) -> dict:
    """One real-time run; its figures, or the reason it failed."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "coop.cli", "run", "--scenario", scenario, "--mode", "realtime"]
        cmd += ["--deadline", "0.0009", "--viewer", "none", "--no-progress", "--out", out, *extra]
        start = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - start
        path = Path(out) / "metrics.json"
        if not path.exists():
            return {"status": proc.returncode, "error": proc.stderr.strip()[-500:], "wall_s": wall}
        m = json.loads(path.read_text())
    robots = m["robots"]
    return {
        "status": proc.returncode,
        "wall_s": round(wall, 1),
        "held": bool(m["object_held"]),
        "miss_pct": 100 * m["deadline_miss"]["ratio"],
        "latency_p99_us": m["latency_us"]["p99"],
        "force_rms_N": {r: v["force_rms_err_N"] for r, v in robots.items()},
        "track_rms_mm": {r: v["track_rms_mm"] for r, v in robots.items()},
        "plant_slip": m.get("plant_slip"),
        "cpu_us_per_step": m.get("cpu_us_per_step"),
        "dashboard_lag_p99_s": (m.get("dashboard_lag_s") or {}).get("p99"),
    }


def _fmt(values, digits: int) -> str:
    return " / ".join("-" if v is None else f"{v:.{digits}f}" for v in values)


def row(i: int, r: dict) -> str:
    if "error" in r:
        return f"| {i} | failed (status {r['status']}): {r['error'][-120:]} |"
    cpu = r["cpu_us_per_step"] or {}
    slip = r["plant_slip"] or {}
    return (
        f"| {i} | {'yes' if r['held'] else '**no**'} | {r['miss_pct']:.2f} % | {r['latency_p99_us']:.0f} µs "
        f"| {_fmt(r['force_rms_N'].values(), 3)} N | {_fmt(r['track_rms_mm'].values(), 3)} mm "
        f"| {slip.get('count', '-')} ({slip.get('total_s', 0.0):.2f} s) "
        f"| {', '.join(f'{k} {v:.0f}' if v is not None else f'{k} -' for k, v in cpu.items())} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--scenario", default="paper")
    parser.add_argument("--json", help="write one JSON object a run to this file")
    parser.add_argument("extra", nargs="*", help="more `coop run` arguments, after --")
    args = parser.parse_args()
    print(f"{args.runs} real-time runs of {args.scenario}, {time.strftime('%Y-%m-%d %H:%M')}")
    print("| run | held | misses | latency p99 | force RMS | tracking RMS | plant slips | CPU µs/step |")
    print("|---|---|---|---|---|---|---|---|")
    results = []
    for i in range(1, args.runs + 1):
        r = one_run(args.scenario, args.extra)
        results.append(r)
        print(row(i, r), flush=True)
        if args.json:
            with open(args.json, "a") as f:
                f.write(json.dumps(r) + "\n")
    done = [r for r in results if "error" not in r]
    held = sum(r["held"] for r in done)
    print(f"\nheld {held} of {args.runs}", end="")
    if done:
        misses = [r["miss_pct"] for r in done]
        print(
            f"; misses median {statistics.median(misses):.2f} % (max {max(misses):.2f} %), "
            f"{sum(m <= 1.0 for m in misses)} of {len(done)} at most 1 %, "
            f"{sum(m <= 0.1 for m in misses)} at most 0.1 %"
        )
        roles = done[0]["cpu_us_per_step"] or {}
        for role in roles:
            vals = [r["cpu_us_per_step"][role] for r in done if (r["cpu_us_per_step"] or {}).get(role)]
            if vals:
                print(f"  {role}: CPU median {statistics.median(vals):.0f} µs/step")
    else:
        print()


if __name__ == "__main__":
    main()
