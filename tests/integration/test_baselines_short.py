"""Each baseline holds the box on `short`, in process, with its default gains: impedance and
force_feedback on both arms (force_feedback with both wrist sensors).

The bounds sit about 1.25x above the figures measured on 2026-12-24 (written beside each, the
larger of the two arms): the run is deterministic, so a bound that trips means the law or its
gains changed, not noise. Every figure comes from the run's own truth (coop/results/metrics.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from coop.launch.inproc import run_inproc
from coop.results import rundir
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))

#: controller -> (force RMS [N], force max [N], tracking RMS [mm], tracking max [mm]) bounds,
#: 1.25x the measured figures in the comment.
BOUNDS = {
    "impedance": (0.21, 0.29, 0.14, 0.17),  # measured 0.1674, 0.2289, 0.1116, 0.1341
    "force_feedback": (0.0033, 0.021, 0.14, 0.17),  # measured 0.0026, 0.0170, 0.1115, 0.1358
}


@pytest.fixture(scope="module", params=sorted(BOUNDS))
def run(request, tmp_path_factory):
    controller = request.param
    changes: dict = {}
    for i in range(len(SHORT.robots)):
        changes[f"robots[{i}].controller"] = controller
        changes[f"robots[{i}].force_sensor"] = controller == "force_feedback"
    out = tmp_path_factory.mktemp(controller)
    metrics = run_inproc(with_overrides(SHORT, **changes), out)
    return controller, metrics, rundir.read_truth(out)


def test_each_baseline_holds_the_box_with_its_measured_errors(run):
    controller, m, _ = run
    assert m["run_complete"] is True and m["object_held"] is True
    assert m["object_slip_mm"] < 0.0025  # measured 0.0018 mm for both
    force_rms, force_max, track_rms, track_max = BOUNDS[controller]
    for r in SHORT.robot_names:
        got = m["robots"][r]
        assert got["force_rms_err_N"] < force_rms, (r, got["force_rms_err_N"])
        assert got["force_max_err_N"] < force_max, (r, got["force_max_err_N"])
        assert got["track_rms_mm"] < track_rms, (r, got["track_rms_mm"])
        assert got["track_max_mm"] < track_max, (r, got["track_max_mm"])


def test_what_the_plant_records_of_a_baseline(run):
    """truth.npz records the baseline's own velocity estimate (its filtered difference, close
    to the true velocity: measured 0.0073 / 0.0082 rad/s RMS) and its desired joints, and no
    torque was clipped or rejected."""
    controller, m, truth = run
    for r in SHORT.robot_names:
        assert np.isfinite(truth[f"{r}.qdot_est"]).all() and np.isfinite(truth[f"{r}.q_d"]).all()
        assert m["robots"][r]["velocity_rms_err_rad_s"] < 0.011, r
        assert m["robots"][r]["torque_clipped"] == 0 and m["robots"][r]["torque_rejected"] == 0
