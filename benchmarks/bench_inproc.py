"""In-process wall time of a scenario, and each agent's compute time per control step.

    .venv/bin/python benchmarks/bench_inproc.py --scenario paper --repeats 1
    .venv/bin/python benchmarks/bench_inproc.py --scenario short --repeats 5

Reports medians over the repeats (the machine is shared and noisy: compare figures measured in
one run, not across runs). The agent compute time is what AgentNode.on_state spends in the
controller-observer (perf_counter around it); the rest of a step is the plant, encoders, the
codec round trip and recording.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

from coop.launch.inproc import run_inproc
from coop.scenario import load_scenario
from coop.scenarios import resolve_scenario_path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="short")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    scenario = load_scenario(resolve_scenario_path(args.scenario))
    walls, per_step, compute = [], [], {name: [] for name in scenario.robot_names}
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory() as out:
            m = run_inproc(scenario, Path(out))
        walls.append(m["loop_wall_s"])
        per_step.append(1e6 * m["loop_wall_s"] / m["steps"])
        for name in scenario.robot_names:
            compute[name].append(m["robots"][name]["compute_us_p50"])
    print(f"scenario {scenario.name}: {scenario.n_steps} steps, {args.repeats} repeats")
    print(
        f"  loop wall time, median: {statistics.median(walls):.2f} s "
        f"(real-time factor {scenario.duration_s / statistics.median(walls):.2f})"
    )
    print(f"  per control step, median: {statistics.median(per_step):.0f} us")
    for name, values in compute.items():
        print(f"  agent {name} compute per step, median of p50: {statistics.median(values):.0f} us")


if __name__ == "__main__":
    main()
