"""coop/results/metrics.py's loss_metrics and robot_metrics' whole-run tracking figures, on the synthetic
truth of test_metrics (windows of the short scenario: hold = [lift_end_s, put_down_start_s] =
[2.8, 4.2] s) with the fingertips on their desired path throughout (test_metrics moves them
50 mm off outside the circle, to catch a wrong tracking window, which would read as creep here);
exact values, tolerance 1e-9."""

import numpy as np
import pytest
from test_metrics import SHORT, synthetic_truth

from coop.results.metrics import OFF_STAND_M, loss_metrics, robot_metrics


def _truth():
    truth = synthetic_truth()
    for r in SHORT.robot_names:
        truth[f"{r}.tip_pos"] = truth[f"{r}.tip_pos_desired"].copy()
    return truth


def test_a_complete_run_that_holds():
    m = loss_metrics(SHORT, _truth())
    assert m["run_complete"] is True and m["object_lost_s"] is None
    assert m["object_creep_max_mm"] == pytest.approx(0.0, abs=1e-9)


def test_lost_at_the_first_zero_force_or_drop_in_the_hold_window():
    truth = _truth()
    t = truth["t"]
    truth["a255.force_normal"] = truth["a255.force_normal"].copy()
    truth["a255.force_normal"][int(np.searchsorted(t, 3.9))] = 0.0
    assert loss_metrics(SHORT, truth)["object_lost_s"] == pytest.approx(3.9, abs=1e-9)
    k = int(np.searchsorted(t, 3.3))
    truth["object.pos"][k:, 2] = SHORT.object.center_on_stand_m[2] + OFF_STAND_M / 2  # dropped
    m = loss_metrics(SHORT, truth)
    assert m["object_lost_s"] == pytest.approx(3.3, abs=1e-9)
    assert m["object_creep_max_mm"] > 10  # it fell tens of mm relative to the fingertips


def test_zero_force_outside_the_hold_window_is_not_a_loss_and_creep_is_measured():
    truth = _truth()
    t = truth["t"]
    truth["a465.force_normal"] = truth["a465.force_normal"].copy()
    truth["a465.force_normal"][int(np.searchsorted(t, 4.5))] = 0.0
    truth["object.pos"][(t >= 3.0) & (t < 3.1), 1] += 0.002  # a 2 mm excursion between circle marks
    m = loss_metrics(SHORT, truth)
    assert m["object_lost_s"] is None and m["object_creep_max_mm"] == pytest.approx(2.0, rel=1e-9)


def test_a_truncated_run_is_not_complete():
    truth = {k: v[:3500] for k, v in _truth().items()}
    m = loss_metrics(SHORT, truth)
    assert m["run_complete"] is False and m["object_lost_s"] is None


def test_whole_run_tracking_peak_and_divergence_time():
    truth = _truth()
    t = truth["t"]
    m = robot_metrics(SHORT, truth, "a465")
    assert m["track_max_run_mm"] == pytest.approx(0.0, abs=1e-9) and m["track_diverged_s"] is None
    # free motion (before the circles, outside the windowed figures): 5 mm at 0.5 s, 12 mm from 1.25 s
    truth["a465.tip_pos"][int(np.searchsorted(t, 0.5)), 2] += 0.005
    truth["a465.tip_pos"][int(np.searchsorted(t, 1.25)) : int(np.searchsorted(t, 1.5)), 0] += 0.012
    m = robot_metrics(SHORT, truth, "a465")
    assert m["track_max_run_mm"] == pytest.approx(12.0, rel=1e-9)
    assert m["track_diverged_s"] == pytest.approx(1.25, abs=1e-9)
    assert m["track_max_mm"] == pytest.approx(0.0, abs=1e-9)  # the circle window saw none of it
    assert robot_metrics(SHORT, truth, "a255")["track_diverged_s"] is None


def test_whole_run_force_peak_sees_a_finger_that_let_go_outside_the_force_window():
    truth = _truth()
    t = truth["t"]
    base = robot_metrics(SHORT, truth, "a255")
    # the synthetic truth is 100 N off outside the force window (test_metrics: to catch a wrong window)
    assert base["force_max_err_run_N"] == pytest.approx(100.0, rel=1e-9)
    truth["a255.force_normal"] = truth["a255.force_normal"].copy()
    k = int(np.searchsorted(t, 2.9))  # lift, before the sine window [3, 4] s
    truth["a255.force_normal"][k] = truth["a255.force_desired"][k] - 140.0  # let go
    m = robot_metrics(SHORT, truth, "a255")
    assert m["force_max_err_run_N"] == pytest.approx(140.0, rel=1e-9)
    assert m["force_max_err_N"] == pytest.approx(base["force_max_err_N"], rel=1e-12)  # the window: unchanged
