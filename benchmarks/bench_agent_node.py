"""One agent's step through its node, hot, in process: what the agent process runs per state.

    cd /tmp && PYTHONPATH=TREE .venv/bin/python TREE/benchmarks/bench_agent_node.py --scenario paper
    ... --scenario short --t0 2.0 --steps 300      (in contact from 2 s to 4.7 s; starts in 1 s)
    ... --set 'robots[0].controller="impedance"' --set 'robots[1].controller="impedance"'

Per state, as :class:`agents.process.AgentProcess` does (the node built, then gc.freeze()):
``AgentNode.on_state`` (the DiagMsg every 50th step, deferred observer update), then
``prepare`` of the next step; the states
are the desired path from t0 (default 30 s: the paper's circles), consecutive. For each robot:
the median and min over WINDOWS windows of STEPS consecutive steps, in µs per step of wall
time and of this thread's CPU time (which a loaded host inflates less), one JSON line per
robot. The node's API is that of main before the controller interface too (the
paper's ControllerObserver behind it), so the same script times both trees (each on
PYTHONPATH, run from outside any checkout: a script's folder and the current directory come
first on sys.path). ``--set`` changes the scenario as ``coop run --set`` does (e.g. another
controller); the states of a controller other than the paper's are the desired joint path of
:class:`agents.desired_table.DesiredTable`, the same inverse kinematics.
"""

from __future__ import annotations

import argparse
import gc
import json
import statistics
import time

import numpy as np

from agents.node import AgentNode
from bus_schema import StateMsg
from coop.scenario.overrides import ScenarioOptions, load_with_overrides

STEPS = 2000
WINDOWS = 9
T0_S = 30.0
DIAG_EVERY = 50  # coop run's --diag-every (its --truth-every)


def desired_joints(node: AgentNode, scenario, robot: str) -> np.ndarray:
    """q_d of every step [rad], (n_steps + 1, n): the paper's controller's own table (also on
    trees before the controller interface), else the same inverse kinematics tabulated anew."""
    c = getattr(node.controller, "observer", node.controller)  # the ControllerObserver
    if hasattr(c, "time_parts"):
        return c.time_parts.q_d
    from agents.desired_table import DesiredTable
    from agents.robot_context import RobotContext

    return DesiredTable(RobotContext(scenario, robot)).q_d


def bench(scenario, robot: str, t0_s: float = T0_S, steps: int = STEPS, windows: int = WINDOWS) -> dict:
    node = AgentNode(scenario, robot)
    q_d = desired_joints(node, scenario, robot)
    T = scenario.control_period_s
    k0 = round(t0_s / T)
    states = []
    for k in range(k0, k0 + steps * windows):
        q = np.array(q_d[k])
        q.flags.writeable = False  # as a decoded state's
        states.append(StateMsg(k, k * T, q))
    node.on_state(states[0], diag=False, defer=True)  # the first state: q_hat(0) = q
    node.prepare(k0 + 1)
    gc.collect()
    gc.freeze()  # as the agent process does once its node is built (agents.process.main)
    wall, cpu = [], []
    for w in range(windows):
        window = states[w * steps : (w + 1) * steps] if w else states[1:steps]
        start, start_cpu = time.perf_counter(), time.thread_time()
        for msg in window:
            node.on_state(msg, diag=msg.seq % DIAG_EVERY == 0, defer=True)
            node.prepare(msg.seq + 1)
        cpu.append((time.thread_time() - start_cpu) / len(window) * 1e6)
        wall.append((time.perf_counter() - start) / len(window) * 1e6)
    return {
        "scenario": scenario.name,
        "robot": robot,
        "controller": scenario.robot(robot).controller,
        "us_per_step_median": round(statistics.median(wall), 2),
        "us_per_step_min": round(min(wall), 2),
        "cpu_us_per_step_median": round(statistics.median(cpu), 2),
        "cpu_us_per_step_min": round(min(cpu), 2),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", action="append", default=None, help="scenario name (repeatable)")
    ap.add_argument("--t0", type=float, default=T0_S, help=f"first state's sim time [s] (default {T0_S})")
    ap.add_argument("--steps", type=int, default=STEPS, help=f"steps a window (default {STEPS})")
    ap.add_argument("--windows", type=int, default=WINDOWS, help=f"windows (default {WINDOWS})")
    ap.add_argument("--set", action="append", default=[], help="FIELD=VALUE, as coop run's (repeatable)")
    args = ap.parse_args()
    for name in args.scenario or ["paper"]:
        sc = load_with_overrides(ScenarioOptions(scenario=name, set=tuple(args.set)))
        for robot in sc.robot_names:
            print(json.dumps(bench(sc, robot, args.t0, args.steps, args.windows)), flush=True)


if __name__ == "__main__":
    main()
