"""The agent's controller step after another process, or another thread, ran on its CPU.

    .venv/bin/python benchmarks/bench_switch.py

Three cells, each in its own processes, all pinned to CPU 0, the paper's a465 at t = 25 s
(held), 3000 steps each. The figure is the step's CPU time (time.thread_time), p50 [µs]:
  alone   one process, steps back to back;
  proc    two processes take turns over a pair of pipes, each doing one step a turn;
  thread  two threads of one process take turns the same way.
"proc" against "alone" is what switching address spaces costs the next step. It is a lower
bound of what a role pays in a run, where Zenoh's threads and the network stack also run
between two steps.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time

import numpy as np

N = 3000


def _controller():
    from agents.controller import ControllerObserver
    from agents.node import initial_poses
    from coop.scenario import load_scenario
    from coop.scenarios import bundled

    scenario = load_scenario(bundled("paper"))
    return ControllerObserver(scenario, "a465"), initial_poses(scenario)["a465"]


def _turns(controller, q, rfd: int, wfd: int, out: list, first: bool) -> None:
    for k in range(N):
        if not first or k > 0:
            os.read(rfd, 1)
        c = time.thread_time()
        controller.step(25.0 + k * 1e-3, q)
        out.append(time.thread_time() - c)
        os.write(wfd, b"x")


def cell(mode: str) -> float:
    """The step's CPU p50 [µs] of one cell."""
    os.sched_setaffinity(0, {0})
    out: list = []
    if mode == "alone":
        controller, q = _controller()
        for k in range(N):
            c = time.thread_time()
            controller.step(25.0 + k * 1e-3, q)
            out.append(time.thread_time() - c)
    elif mode == "proc":
        a_r, a_w = os.pipe()
        b_r, b_w = os.pipe()
        pid = os.fork()
        controller, q = _controller()
        if pid == 0:
            _turns(controller, q, b_r, a_w, [], False)
            os._exit(0)
        _turns(controller, q, a_r, b_w, out, True)
        os.waitpid(pid, 0)
    else:
        a_r, a_w = os.pipe()
        b_r, b_w = os.pipe()
        (c1, q1), (c2, q2) = _controller(), _controller()
        other = threading.Thread(target=_turns, args=(c2, q2, b_r, a_w, [], False))
        other.start()
        _turns(c1, q1, a_r, b_w, out, True)
        other.join()
    return float(np.percentile(out, 50) * 1e6)


def main() -> None:
    if len(sys.argv) == 3 and sys.argv[1] == "--cell":
        print(f"{cell(sys.argv[2]):.1f}")
        return
    print("controller step CPU p50 [µs], pinned to CPU 0, two rounds")
    for mode in ("alone", "proc", "thread") * 2:
        cmd = [sys.executable, __file__, "--cell", mode]
        p = subprocess.run(cmd, capture_output=True, text=True, check=True)
        print(f"  {mode:7s} {p.stdout.strip()}")


if __name__ == "__main__":
    main()
