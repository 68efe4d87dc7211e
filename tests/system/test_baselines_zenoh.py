"""The baselines over Zenoh: the same numbers as in process, bit for bit, with the wrist force
reading on the bus.

One `coop run` (plant, two agent processes, no dashboard) of `short` cut at 2.5 s, past the
contact at 2 s, so that force_feedback's loop and its sensor reading are in play: the A465 on
force_feedback (with its wrist sensor), the A255 on impedance, a scenario that mixes
controllers. The in-process rerun of its scenario.toml gives truth.npz bit-identical.
"""

from __future__ import annotations

import numpy as np

from coop.launch.inproc import run_inproc
from coop.results import rundir
from coop.scenario import load_scenario
from tests.processes import HANG_GUARD_S, cli

DURATION_S = 2.5
MIXED = (
    "--set", 'robots[0].controller="force_feedback"', "--set", "robots[0].force_sensor=true",
    "--set", 'robots[1].controller="impedance"',
)  # fmt: skip


def test_baselines_over_zenoh_equal_the_in_process_run(tmp_path):
    out = tmp_path / "zenoh"
    p = cli(
        "run", "--scenario", "short", *MIXED, "--duration", str(DURATION_S), "--no-dashboard",
        "--no-progress", "--out", str(out), timeout=HANG_GUARD_S,
    )  # fmt: skip
    assert p.returncode == 0, p.stdout + p.stderr[-3000:]
    m = rundir.read_metrics(out)
    assert m["transport"] == "zenoh" and m["steps"] == 2500
    scenario = load_scenario(out / rundir.SCENARIO)
    assert [r.controller for r in scenario.robots] == ["force_feedback", "impedance"]
    assert [r.force_sensor for r in scenario.robots] == [True, False]
    run_inproc(scenario, tmp_path / "inproc", stop_after_s=DURATION_S)
    a, b = rundir.read_truth(tmp_path / "inproc"), rundir.read_truth(out)
    assert a.keys() == b.keys()
    assert [k for k in a if not np.array_equal(a[k], b[k])] == []
    # the run reached the contact: both fingers push (the 15 N/s ramp is at 7.5 N at 2.5 s)
    assert a["a465.force_normal"][-1] > 5.0 and a["a255.force_normal"][-1] > 5.0
