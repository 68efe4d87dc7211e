"""Waking up: what a sleep between two control steps does to the next step's compute.

One agent (the a465 of the paper scenario, in contact from step 30 000 on) computes steps
back to back, then with a 0.5 ms sleep or wait before each step (as a control loop does
between its periods), and then the same with the CPUs kept out of deep idle states through
``/dev/cpu_dma_latency`` (:mod:`coop.runtime.cpu_latency`; root only). Figures: p50 of
``AgentNode.on_state`` plus ``prepare`` [µs] over 3000 steps, each mode in a process of its
own (the PM QoS request lasts as long as the process).

Run: ``.venv/bin/python benchmarks/bench_wakeup.py`` (about 30 s).
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time

import numpy as np

MODES = ("none", "spin", "sleep", "event")


def measure(mode: str, hold: bool, steps: int = 3000) -> float:
    """p50 [µs] of one step's compute after ``mode`` ("none", "spin", "sleep", "event")."""
    from agents.node import AgentNode
    from bus_schema import StateMsg
    from coop.runtime import cpu_latency
    from coop.scenario import load_scenario
    from coop.scenarios import bundled
    from plant.plant import Plant

    if hold:
        cpu_latency.hold(0, "bench")
    sc = load_scenario(bundled("paper"))
    name = sc.robot_names[0]
    node = AgentNode(sc, name)
    q0 = Plant(sc).joint_positions(name)
    T, wait, event = sc.control_period_s, 0.0005, threading.Event()
    out = []
    for k in range(30_000, 30_000 + steps):
        if mode == "sleep":
            time.sleep(wait)
        elif mode == "event":
            event.wait(wait)
        elif mode == "spin":
            until = time.perf_counter() + wait
            while time.perf_counter() < until:
                pass
        msg = StateMsg(seq=k, sim_time_s=k * T, q=q0)
        start = time.perf_counter()
        node.on_state(msg, diag=False, defer=True)
        node.prepare(k + 1)
        out.append(time.perf_counter() - start)
    return float(np.median(out) * 1e6)


def main() -> None:
    if len(sys.argv) == 3:
        print(json.dumps(measure(sys.argv[1], sys.argv[2] == "hold")))
        return
    print("| before each step | CPUs free to idle [µs] | /dev/cpu_dma_latency = 0 [µs] |")
    print("|---|---|---|")
    for mode in MODES:
        cells = []
        for hold in ("free", "hold"):
            done = subprocess.run(
                [sys.executable, __file__, mode, hold], capture_output=True, text=True, check=True
            )
            cells.append(f"{json.loads(done.stdout.strip().splitlines()[-1]):.0f}")
        print(f"| {mode} | {cells[0]} | {cells[1]} |")


if __name__ == "__main__":
    main()
