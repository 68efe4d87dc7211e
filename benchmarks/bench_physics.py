"""The plant's physics per control step, by phase, for two contact-solver settings side by side.

Runs the scenario in process once per setting, alternated ``--repeats`` times, each run in a
process of its own, with a timer around ``Plant.step`` (the MuJoCo substeps of one control
period). Settings are ``NOSLIP_ITERATIONS,IMPRATIO`` of :mod:`plant.scene`; the default pair is
the scene before issue 10's physics change (20 noslip iterations, impratio 10) and today's
(no noslip pass, impratio 100).

    .venv/bin/python benchmarks/bench_physics.py --scenario paper --repeats 2

Prints, per setting and run: Plant.step p50 [µs] in free motion (0-15 s), lift (15-20 s),
circles (20-70 s) and put-down (70-90 s), its total [s], and the process's user CPU [s].
The machine is shared: compare the two settings within one invocation.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SETTINGS = ("20,10", "0,100")
PHASES_S = ((0, 15), (15, 20), (20, 70), (70, 90))


def measure(scenario_name: str, setting: str) -> dict:
    """One in-process run with ``setting``; Plant.step's figures (see the module docstring)."""
    import plant.plant as plant_mod
    import plant.scene as scene
    from coop.launch.inproc import run_inproc
    from coop.scenario import load_scenario
    from coop.scenarios import bundled

    noslip, impratio = setting.split(",")
    scene.NOSLIP_ITERATIONS, scene.IMPRATIO = int(noslip), float(impratio)
    step, spent = plant_mod.Plant.step, []

    def timed_step(self) -> None:
        start = time.perf_counter()
        step(self)
        spent.append(time.perf_counter() - start)

    plant_mod.Plant.step = timed_step
    sc = load_scenario(bundled(scenario_name))
    with tempfile.TemporaryDirectory() as out:
        run_inproc(sc, Path(out))
    us = np.asarray(spent) * 1e6
    T = sc.control_period_s
    phases = {
        f"{lo}-{hi} s": float(np.median(us[round(lo / T) : round(hi / T)]))
        for lo, hi in PHASES_S
        if us[round(lo / T) : round(hi / T)].size
    }
    return {
        "p50_us": phases,
        "total_s": float(us.sum() / 1e6),
        "user_cpu_s": resource.getrusage(resource.RUSAGE_SELF).ru_utime,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--one", metavar="SETTING", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(measure(args.scenario, args.one)))
        return
    rows = []
    for _ in range(args.repeats):
        for setting in SETTINGS:
            done = subprocess.run(
                [sys.executable, __file__, "--scenario", args.scenario, "--one", setting],
                capture_output=True,
                text=True,
                check=True,
            )
            rows.append((setting, json.loads(done.stdout.strip().splitlines()[-1])))
    phases = list(rows[0][1]["p50_us"])
    print(
        "| noslip, impratio | "
        + " | ".join(f"Plant.step p50 {p} [µs]" for p in phases)
        + " | Plant.step total [s] | user CPU [s] |"
    )
    print("|---" * (len(phases) + 3) + "|")
    for setting, r in rows:
        cells = " | ".join(f"{r['p50_us'][p]:.0f}" for p in phases)
        print(f"| {setting} | {cells} | {r['total_s']:.1f} | {r['user_cpu_s']:.1f} |")


if __name__ == "__main__":
    main()
