"""What one sleep costs in CPU: the price of every wake-up a real-time step pays.

    .venv/bin/python benchmarks/bench_sleep_cpu.py [--sleeps 3000]

Each role sleeps between the events of a step (the plant until the period's start and while it
polls for the torques; Zenoh's threads and an agent's ``recv()`` block on futexes). This
script sleeps for 100, 300 and 600 µs, ``--sleeps`` times each, and prints the thread's CPU per
sleep (``time.thread_time``: the syscall, the timer, the switch out and back, and the cold
caches after it) and how late it woke, in three settings: plain, with ``/dev/cpu_dma_latency``
held at 0 (:mod:`coop.runtime.cpu_latency`), and under SCHED_FIFO as well
(:mod:`coop.runtime.rt_priority`; normal scheduling where it is refused), as the roles run.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

from coop.runtime import cpu_latency, rt_priority

SETTINGS = ("plain", "cpu_dma_latency 0", "cpu_dma_latency 0 + SCHED_FIFO")
DURATIONS_S = (100e-6, 300e-6, 600e-6)


def measure(setting: str, sleeps: int) -> list[str]:
    if setting != "plain":
        cpu_latency.hold(0, "bench")
    if setting.endswith("SCHED_FIFO"):
        rt_priority.apply(rt_priority.DEFAULT_PRIORITY, "bench", quiet=True)
    rows = []
    for d in DURATIONS_S:
        cpu0, late = time.thread_time(), 0.0
        for _ in range(sleeps):
            t = time.perf_counter()
            time.sleep(d)
            late += time.perf_counter() - t - d
        cpu_us = (time.thread_time() - cpu0) / sleeps * 1e6
        rows.append(f"| {setting} | {d * 1e6:.0f} | {cpu_us:.1f} | {late / sleeps * 1e6:.1f} |")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sleeps", type=int, default=3000)
    ap.add_argument("--one", help=argparse.SUPPRESS)  # one setting, in a process of its own
    args = ap.parse_args()
    if args.one:
        print("\n".join(measure(args.one, args.sleeps)))
        return
    print("| setting | sleep [µs] | CPU per sleep [µs] | woke late by [µs, mean] |")
    print("|---|---|---|---|")
    for setting in SETTINGS:  # each in its own process: the latency hold and FIFO are per process
        cmd = [sys.executable, __file__, "--one", setting, "--sleeps", str(args.sleeps)]
        print(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.rstrip(), flush=True)


if __name__ == "__main__":
    main()
