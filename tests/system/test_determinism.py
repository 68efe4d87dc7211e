"""Determinism (issue 5, section 6), and a dashboard that dies (section 2).

Two lockstep runs of the short scenario with the same seed, each over Zenoh with its own
processes, give bit-identical truth.npz. The second run's dashboard is SIGKILLed mid-run:
the plant never waits for the dashboard, so control goes on, the run completes, and the
numbers are the same bit for bit.
"""

from __future__ import annotations

import signal

import numpy as np

from bus_schema import keys
from coop.results import rundir
from coop.runtime.session import free_port
from tests.processes import ROBOTS, coop, finish, role_args, watching_steps


def test_two_lockstep_runs_are_bit_identical_even_if_the_dashboard_dies(tmp_path):
    first = tmp_path / "first"
    code, log = finish(
        coop(
            "run",
            "--scenario",
            "short",
            "--seed",
            "3",
            "--noise",
            "1e-4",
            "--out",
            str(first),
            "--no-progress",
        ),
    )
    assert code == 0, log

    second = tmp_path / "second"
    run, port = keys.new_run_id(), free_port()
    noise = ["--seed", "3", "--noise", "1e-4"]
    plant = coop(*role_args(run, port, "plant", *noise, "--out", str(second)))
    # Watching before the agents start: on a loaded host this 6 s run was over before a test
    # that began to look after them had connected.
    with watching_steps(port, run, plant) as wait_for_step:
        agents = [coop(*role_args(run, port, "agent", "--robot", r, *noise)) for r in ROBOTS]
        dash = coop(*role_args(run, port, "dashboard", *noise))
        wait_for_step(2000)
        dash.send_signal(signal.SIGKILL)
    results = [finish(p) for p in (plant, *agents)]
    finish(dash)
    assert [c for c, _ in results] == [0, 0, 0], results
    assert dash.returncode == -signal.SIGKILL

    m = rundir.read_metrics(second)
    assert m["steps"] == 6000 and m["faults"] == [] and m["end_reason"] == "complete"
    a, b = rundir.read_truth(first), rundir.read_truth(second)
    assert a.keys() == b.keys()
    assert [k for k in a if not np.array_equal(a[k], b[k])] == []
    assert np.any(a["a465.q_measured"] != a["a465.q"])  # the seeded noise was on
