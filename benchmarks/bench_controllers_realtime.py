"""Every built-in controller and the README's example on the paper, in real time at 1 kHz.

    .venv/bin/python benchmarks/bench_controllers_realtime.py [--controllers paper,impedance,...]
        [--scenario paper] [--deadline 0.0009] [--duration S]

For each controller in turn (both arms on it; ``force_feedback`` with both wrist sensors on;
``joint_pd``: the A255 on examples/joint_pd.py beside the paper's A465, as
examples/joint_pd.toml runs it), ``coop run --mode realtime --viewer none`` over Zenoh, then
one JSON line from the run's metrics.json: held, the misses (count, steps, ratio: count over
steps x robots), the latency percentiles, the force
and tracking errors per robot, and the CPU per step of every role [µs]. The runs are in turn,
never side by side: each has the cores it finds (say the load average beside the figures).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = f"{REPO / 'examples' / 'joint_pd.py'}:JointPD"

#: controller name -> the --set arguments that put both arms (or the example's one) on it
SETTINGS: dict[str, list[str]] = {
    "paper": [],
    "impedance": ['robots[0].controller="impedance"', 'robots[1].controller="impedance"'],
    "force_feedback": [
        'robots[0].controller="force_feedback"',
        'robots[1].controller="force_feedback"',
        "robots[0].force_sensor=true",
        "robots[1].force_sensor=true",
    ],
    "joint_pd": [f'robots[1].controller="{EXAMPLE}"'],
}


def row(name: str, metrics: dict) -> dict:
    miss = metrics.get("deadline_miss") or {}
    return {
        "controller": name,
        "held": metrics["object_held"],
        "misses": miss.get("count"),
        "steps": metrics["steps"],
        "miss_ratio": miss.get("ratio"),
        "latency_us": metrics.get("latency_us"),
        "force_rms_N": {r: round(v["force_rms_err_N"], 3) for r, v in metrics["robots"].items()},
        "track_rms_mm": {r: round(v["track_rms_mm"], 3) for r, v in metrics["robots"].items()},
        "track_max_mm": {r: round(v["track_max_mm"], 3) for r, v in metrics["robots"].items()},
        "cpu_us_per_step": metrics.get("cpu_us_per_step"),
        "load_average_1min": round(os.getloadavg()[0], 2),
    }


def markdown(rows: list[dict]) -> str:
    """The rows as the README's table: held, misses, the worse arm's errors, CPU per step."""
    lines = [
        "| controller | held | misses | latency p50 / p99 [µs] | force RMS [N] | tracking RMS (max) [mm] "
        "| CPU per step, plant / agents [µs] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        robots = list(r["force_rms_N"])
        lat, cpu = r["latency_us"] or {}, r["cpu_us_per_step"] or {}
        nan = float("nan")
        track = " / ".join(f"{r['track_rms_mm'][n]:.3f} ({r['track_max_mm'][n]:.3f})" for n in robots)
        agents = " / ".join(f"{cpu.get(n, nan):.0f}" for n in robots)
        misses = f"{100 * r['miss_ratio']:.2f} % ({r['misses']} of {r['steps'] * len(robots)})"
        latency = f"{lat.get('p50', nan):.0f} / {lat.get('p99', nan):.0f}"
        force = f"{max(r['force_rms_N'].values()):.3f}"
        plant = f"{cpu.get('plant', nan):.0f}"
        cells = [r["controller"], str(r["held"]), misses, latency, force, track, f"{plant} / {agents}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--controllers", default=",".join(SETTINGS), help="comma-separated, of " + ", ".join(SETTINGS)
    )
    parser.add_argument("--scenario", default="paper")
    parser.add_argument("--deadline", default="0.0009")
    parser.add_argument("--duration", help="stop after this much sim time [s] (default: the scenario's)")
    parser.add_argument(
        "--table", metavar="JSONL", help="print the README's table of these rows instead of running"
    )
    args = parser.parse_args()
    if args.table:
        print(
            markdown([json.loads(line) for line in Path(args.table).read_text().splitlines() if line.strip()])
        )
        return
    names = args.controllers.split(",")
    unknown = [n for n in names if n not in SETTINGS]
    if unknown:
        parser.error(f"--controllers: {', '.join(unknown)} unknown; give some of {', '.join(SETTINGS)}")
    for name in names:
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [sys.executable, "-m", "coop.cli", "run", "--scenario", args.scenario, "--mode", "realtime"]
            cmd += ["--deadline", args.deadline, "--viewer", "none", "--no-progress", "--out", tmp]
            cmd += ["--duration", args.duration] if args.duration else []
            for setting in SETTINGS[name]:
                cmd += ["--set", setting]
            p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if p.returncode not in (0, 3):  # 3: completed, the object lost: still a row
                raise SystemExit(
                    f"bench_controllers_realtime: {name} failed ({p.returncode}): {p.stderr[-2000:]}"
                )
            print(json.dumps(row(name, json.loads((Path(tmp) / "metrics.json").read_text()))), flush=True)


if __name__ == "__main__":
    main()
