"""A host that stalls the plant or an agent (SIGSTOP, then SIGCONT, as a shared host's
scheduler does to a process it deschedules) does not reach the object.

Each test runs the short scenario in real time at 1 kHz through benchmarks/bench_stall.py,
which stops one role for 100 ms every 1.5 s from 1 s after the first truth (3 or 4 stalls in
the 6 s), and reads the figures of the run's metrics.json:

- the plant stalled: its world pauses (--plant-slip pause, the default), each stall counts as
  a slip, and the errors are the unstalled run's;
- an agent stalled: the plant applies its horizon (agents/feedforward.py, the held torque plus
  the feedforward's change since its step), the agent carries its observer over the gap
  (agents/observer.py), and the errors are the unstalled run's;
- in both, metrics.json's "cpu_us_per_step" has a positive entry for every role.

The runs get the bus's own latency (tests.processes.REALTIME_LOOP_ENV): the stress harness's
1-3 ms a put loses the box in real time with no stall at all. Their roles run at SCHED_FIFO
40 (tests.processes.ABOVE_OTHER_RUNS), above another run's 20.

Real time on shared cores is not deterministic: the bounds are about 1.25 times the worst of
the runs measured here (their figures are beside each bound), and speed is never asserted.
"""

from __future__ import annotations

import json
import subprocess
import sys

from tests.processes import ABOVE_OTHER_RUNS, HANG_GUARD_S, REALTIME_LOOP_ENV, REPO, ROBOTS

STALL = [sys.executable, str(REPO / "benchmarks" / "bench_stall.py"), "--scenario", "short"]
STALL += ["--stop-ms", "100", "--every-s", "1.5", "--first-s", "1.0"]


def stalled_run(role: str, *extra: str) -> dict:
    p = subprocess.run(
        [*STALL, "--role", role, "--", *ABOVE_OTHER_RUNS, *extra],
        env=REALTIME_LOOP_ENV,
        capture_output=True,
        text=True,
        timeout=HANG_GUARD_S,
    )
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def check_stalls(m: dict) -> None:
    """The premise of the bounds: 3 or more stalls of about 100 ms (bench_stall.py resumes the
    role from a SCHED_FIFO thread above the roles). Measured max 100.1 ms idle,
    107.9-117.0 ms beside a paper run; stalls of 185 ms (the thread at normal priority beside
    that run) gave 0.206 mm, over the tracking bound."""
    print(f"\n{m['stalls']} stalls, mean {m['stall_ms_mean']:.1f} ms, max {m['stall_ms_max']:.1f} ms")
    assert m["stalls"] >= 3, m
    assert m["stall_ms_max"] <= 150.0, m


def check_cpu(m: dict) -> None:
    cpu = m["cpu_us_per_step"]
    assert set(cpu) == {"plant", *ROBOTS, "dashboard"}, cpu
    assert all(v is not None and v > 0 for v in cpu.values()), cpu


def test_a_stalled_plant_pauses_its_world_and_the_object_does_not_feel_it():
    m = stalled_run("plant")
    assert m["held"], m
    check_stalls(m)
    slip = m["plant_slip"]
    assert slip["mode"] == "pause" and slip["count"] >= m["stalls"], slip  # each stall a slip
    assert slip["total_s"] >= 0.09 * m["stalls"], slip  # ~100 ms each
    for r in ROBOTS:
        # measured 0.3993 N (the lockstep's 0.3994 N) and max 0.148 / 0.114 mm (a465 / a255)
        assert m["force_rms_N"][r] <= 0.50, m
        assert m["track_max_mm"][r] <= 0.19, m
    check_cpu(m)


def test_a_stalled_agent_costs_the_object_little_the_plant_follows_its_horizon():
    m = stalled_run("a255")
    assert m["held"], m
    check_stalls(m)
    for r in ROBOTS:
        # measured 0.3994 N and max 0.148 / 0.113 mm, the lockstep's figures: the horizon kept
        # the stalled arm on its path, and its observer was carried over the gap
        assert m["force_rms_N"][r] <= 0.50, m
        assert m["track_max_mm"][r] <= 0.19, m
    check_cpu(m)
