"""Where the wall time of one lockstep step goes, role by role, over the bus.

    .venv/bin/python benchmarks/bench_anatomy.py --scenario short
    .venv/bin/python benchmarks/bench_anatomy.py --scenario short -- --no-dashboard

Runs ``coop run --viewer none`` (plus any arguments after ``--``) with the time stamps of
``benchmarks/anatomy_site/sitecustomize.py`` in the plant and the agents, then prints, per
section of a step, its p50, mean and p90 over the steps [µs]. Wall times come from
time.perf_counter (CLOCK_MONOTONIC, one clock for all processes), "cpu" rows from the
thread's own CPU clock. The stamps cost a few µs a step; compare runs of this script with
each other, not with uninstrumented runs.

Sections, for step k:
  plant puts       the plant publishes the states k (from its exchange's call to `during`)
  plant during     it records row k while the agents compute
  plant wait       it waits for the torques k (`_collect`)
  plant after      apply the torques, the physics, the truth and states of k + 1
  <r> wake         from the plant's call to agent r's handler running (the states' trip)
  <r> compute      decode, checks and the controller step (wall); "cpu": the step's CPU
  <r> send         encode and put the torque (and every few steps the DiagMsg)
  <r> put          the torque put alone (wall; "cpu": the calling thread's CPU)
  <r> prepare      the observer's update and the next step's time part
  <r> arrive       from the torque's put to the plant taking it (the trip back, and the
                   plant's turn: it takes the robots in name order)
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

SITE = Path(__file__).resolve().parent / "anatomy_site"
SKIP = 100  # steps of start-up left out


def plant_steps(log: list) -> list[dict]:
    steps: list[dict] = []
    for e in log:
        if e[0] == "call":
            steps.append({"call": e[1], "take": {}})
        elif e[0] == "take":
            steps[-1]["take"].setdefault(e[1], e[2])
        else:
            steps[-1][e[0]] = e[1]
    return steps


def sections(plant: list[dict], agents: dict[str, list]) -> dict[str, np.ndarray]:
    """Per section, its duration at every step [s]."""
    kinds = ("sample", "step", "prepare", "put")
    per = {r: {kind: [e for e in log if e[0] == kind] for kind in kinds} for r, log in agents.items()}
    n = min([len(plant) - 1] + [len(p["sample"]) for p in per.values()])
    out: dict[str, list] = {}

    def add(name, value):
        out.setdefault(name, []).append(value)

    for k in range(SKIP, n):
        s = plant[k]
        add("plant puts", s["during"] - s["call"])
        add("plant during", s["during_end"] - s["during"])
        add("plant wait", s["col_end"] - s["col"])
        add("plant after", plant[k + 1]["call"] - s["ret"])
        for r, p in per.items():
            sample, step, prep = p["sample"][k], p["step"][k], p["prepare"][k]
            add(f"{r} wake", sample[1] - s["call"])
            add(f"{r} compute", step[2] - sample[1])
            add(f"{r} compute cpu", step[3])
            add(f"{r} send", prep[1] - step[2])
            add(f"{r} put", p["put"][k][1])
            add(f"{r} put cpu", p["put"][k][2])
            add(f"{r} prepare", prep[2] - prep[1])
            add(f"{r} arrive", s["take"][r] - prep[1])
    calls = np.array([s["call"] for s in plant[SKIP:n]])
    out["step"] = list(np.diff(calls))
    return {k: np.asarray(v) for k, v in out.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="short")
    parser.add_argument("extra", nargs="*", help="more `coop run` arguments, after --")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        env = {**os.environ, "COOP_ANATOMY_DIR": tmp}
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(SITE), env.get("PYTHONPATH")]))
        cmd = [sys.executable, "-m", "coop.cli", "run", "--scenario", args.scenario, "--no-progress"]
        if "--no-dashboard" not in args.extra:  # the viewer flag is the dashboard's
            cmd += ["--viewer", "none"]
        cmd += ["--out", str(out), *args.extra]
        if subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL).returncode != 0:
            sys.exit(f"bench_anatomy: the run failed: {' '.join(cmd)}")
        m = json.loads((out / "metrics.json").read_text())
        if m["mode"] != "lockstep" or m["transport"] != "zenoh":
            sys.exit("bench_anatomy: only a lockstep run over Zenoh has these sections")
        plant = plant_steps(json.loads((Path(tmp) / "plant.json").read_text()))
        agents = {r: json.loads((Path(tmp) / f"agent_{r}.json").read_text()) for r in m["robots"]}
    rows = sections(plant, agents)
    print(f"{args.scenario}, lockstep over Zenoh: loop {m['loop_wall_s']:.2f} s for {m['steps']} steps")
    print(f"{'section':22s} {'p50':>8s} {'mean':>8s} {'p90':>8s}  [µs]")
    for name, v in rows.items():
        v = 1e6 * v
        print(f"{name:22s} {np.percentile(v, 50):8.1f} {v.mean():8.1f} {np.percentile(v, 90):8.1f}")


if __name__ == "__main__":
    main()
