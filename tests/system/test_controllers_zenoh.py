"""A user's controller over Zenoh: the README's example (examples/joint_pd.py on the A255, the
paper on the A465) in its own agent process gives the in-process run's truth.npz bit for bit,
and its named diagnostics reach the dashboard and the recording."""

from __future__ import annotations

import json

import numpy as np

from agents.controller_api import RobotContext
from coop.launch.inproc import run_inproc
from coop.results import rundir
from coop.scenario import load_scenario
from tests.integration.test_dashboard_rerun import read_rrd
from tests.processes import HANG_GUARD_S, REPO, cli

DURATION_S = 2.5  # into the contact (from t = 2 s): the force term of the example acts


def test_the_example_over_zenoh_equals_in_process_and_its_diagnostics_are_drawn(tmp_path):
    zenoh = tmp_path / "zenoh"
    p = cli(
        "run", "--scenario", str(REPO / "examples" / "joint_pd.toml"), "--duration", str(DURATION_S),
        "--viewer", "none", "--no-progress", "--out", str(zenoh), timeout=HANG_GUARD_S,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    inproc = tmp_path / "inproc"
    run_inproc(load_scenario(zenoh / rundir.SCENARIO), inproc, stop_after_s=DURATION_S)
    a, b = rundir.read_truth(zenoh), rundir.read_truth(inproc)
    assert a.keys() == b.keys() and len(a["t"]) == 2500
    assert [k for k in a if not np.array_equal(a[k], b[k], equal_nan=True)] == []

    dash = json.loads((zenoh / "dashboard.json").read_text())
    assert dash["rejected"] == 0 and dash["unpaired"] == 0, dash
    rrd = read_rrd(zenoh / "recording.rrd")
    errors = rrd["/diagnostics/a255/error_mrad"]
    truths = dash["received"]["truth"]  # one DiagMsg paired with each (--truth-every 50)
    assert errors["rows"] == truths == 50
    assert len(errors["values"][0]) == 3  # one series per joint
    assert not any(e.startswith("/diagnostics/a465") for e in rrd)  # the paper keeps its own look
    # the example's own error, as it sent it: q_d(t_k) - q of the state of step k [mrad]
    k = np.round(np.array(errors["t"]) / 1e-3).astype(int)
    assert k.tolist() == list(range(0, 2500, 50))
    ctx = RobotContext(load_scenario(zenoh / rundir.SCENARIO), "a255")
    want = [1e3 * (ctx.desired_joints(a["t"][i])[0] - a["a255.q_measured"][i]) for i in k]
    assert np.array_equal(np.array(errors["values"]), np.array(want))
    assert np.abs(want).max() > 0.1  # 1.18 mrad measured: a real error, not zeros
