"""coop/results/metrics.py at the edges of its windows, on synthetic truths whose figures are
known in closed form: the slip sampled once per turn (several turns, one, none), the creep
against the hold's first row, the 1 s edge of the velocity and torque-rate windows, the
divergence threshold, the hold's force and height thresholds, several sine force segments,
and the empty windows of a run cut short (NaN or None, and no NumPy warning).

The mutation run of 2026-12-24 found these unpinned (docs/mutation.md): test_metrics.py's
windows hold whole multiples of everything. Tolerances: 1e-9 relative (a few float64 terms).
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
from test_metrics import SHORT, synthetic_truth

from coop.results.metrics import (
    DIVERGED_MM,
    OFF_STAND_M,
    force_window,
    loss_metrics,
    object_metrics,
    robot_metrics,
)
from coop.scenario.desired_force import DesiredForce

REL = 1e-9


def _with_omega(omega_rad_s: float):
    return dataclasses.replace(SHORT, path=dataclasses.replace(SHORT.path, circle_omega_rad_s=omega_rad_s))


def _in_grasp(truth: dict, offset_m: np.ndarray) -> dict:
    """The object at the fingertips' mean plus ``offset_m`` (per row): its relative position."""
    mean = np.mean([truth[f"{r}.tip_pos"] for r in SHORT.robot_names], axis=0)
    truth["object.pos"] = mean + offset_m
    return truth


def _drift_and_pulse(t: np.ndarray) -> np.ndarray:
    """1 mm/s along y from the circle's start at 3 s, plus 2 mm along y for 3.45 <= t <= 3.55 s."""
    offset = np.zeros((len(t), 3))
    offset[:, 1] = 0.001 * (t - 3.0) + np.where((t >= 3.45) & (t <= 3.55), 0.002, 0.0)
    return offset


def test_the_slip_is_sampled_once_per_turn_of_several():
    """omega = 4 pi rad/s: two turns on 3..4 s, marks at 3.0, 3.5 and 4.0 s, where the relative
    position is 0, 0.5 + 2 (the pulse) and 1 mm: the slip is 2.5 mm. Sampled at the circle's
    start and end only it would read 1 mm; against the second mark, 2.0 mm."""
    truth = synthetic_truth()
    _in_grasp(truth, _drift_and_pulse(truth["t"]))
    assert object_metrics(_with_omega(4 * np.pi), truth)["object_slip_mm"] == pytest.approx(2.5, rel=REL)


def test_slow_circles_give_one_mark_and_no_circle_gives_both_ends():
    """omega = 0.5 rad/s: one turn is 12.6 s, longer than the 1 s of circles, so only the start is
    sampled (slip 0); omega = 0 (no circle): the start and the end, 1 mm apart."""
    truth = synthetic_truth()
    _in_grasp(truth, _drift_and_pulse(truth["t"]))
    assert object_metrics(_with_omega(0.5), truth)["object_slip_mm"] == 0.0
    assert object_metrics(_with_omega(0.0), truth)["object_slip_mm"] == pytest.approx(1.0, rel=REL)


def test_the_creep_is_against_the_holds_first_row():
    """A constant 3 mm offset (not creep) and 1 mm/s along y from lift_end_s = 2.8 s: over the
    hold [2.8, 4.2] s the creep is 1.4 mm."""
    truth = synthetic_truth()
    t = truth["t"]
    offset = np.zeros((len(t), 3))
    offset[:, 2] = 0.003
    offset[:, 1] = 0.001 * np.clip(t - 2.8, 0.0, None)
    _in_grasp(truth, offset)
    assert loss_metrics(SHORT, truth)["object_creep_max_mm"] == pytest.approx(1.4, rel=REL)


def test_the_velocity_and_torque_rate_windows_start_at_one_second():
    """An error on the row t = 1.0 s alone (in the window t >= 1 s, M = 5000 rows): RMS |e| /
    sqrt(M); a torque step of c between the rows 1.0 s and 1.001 s: a rate c / T over one of the
    4999 differences that start at t >= 1 s."""
    truth = synthetic_truth()
    t, T = truth["t"], SHORT.control_period_s
    k = int(np.flatnonzero(t == 1.0)[0])
    e = np.array([0.3, 0.0, 0.4])  # |e| = 0.5 rad/s
    truth["a465.qdot_est"] = truth["a465.qdot"].copy()
    truth["a465.qdot_est"][k] += e
    c = 2.0
    truth["a465.tau"] = np.zeros((len(t), 3))
    truth["a465.tau"][k + 1 :, 0] = c
    m = robot_metrics(SHORT, truth, "a465")
    assert m["velocity_rms_err_rad_s"] == pytest.approx(0.5 / math.sqrt(len(t) - k), rel=REL)
    assert m["torque_chatter_Nm_s"] == pytest.approx(c / T / math.sqrt(len(t) - 1 - k), rel=REL)


def test_a_tracking_error_of_exactly_the_threshold_is_not_divergence():
    truth = synthetic_truth()
    n = len(truth["t"])
    truth["a465.tip_pos_desired"] = np.zeros((n, 3))
    truth["a465.tip_pos"] = np.zeros((n, 3))
    truth["a465.tip_pos"][1500, 0] = DIVERGED_MM / 1000  # 1000 * 0.01 is 10.0 exactly
    m = robot_metrics(SHORT, truth, "a465")
    assert m["track_max_run_mm"] == DIVERGED_MM and m["track_diverged_s"] is None
    truth["a465.tip_pos"][2500, 0] = np.nextafter(DIVERGED_MM / 1000, 1.0)
    assert robot_metrics(SHORT, truth, "a465")["track_diverged_s"] == pytest.approx(2.5, abs=1e-9)


def test_the_holds_thresholds_a_small_force_counts_and_exactly_the_lift_height_does_not():
    base = synthetic_truth()
    k = int(np.searchsorted(base["t"], 3.7))
    truth = {**base, "a465.force_normal": base["a465.force_normal"].copy()}
    truth["a465.force_normal"][k] = 0.5  # pushes, if lightly [N]
    assert object_metrics(SHORT, truth)["object_held"] is True
    truth = {**base, "object.pos": base["object.pos"].copy()}
    truth["object.pos"][k, 2] = SHORT.object.center_on_stand_m[2] + OFF_STAND_M  # not above it
    assert object_metrics(SHORT, truth)["object_held"] is False
    assert loss_metrics(SHORT, truth)["object_lost_s"] == pytest.approx(3.7, abs=1e-9)


def test_the_force_window_is_the_union_of_the_sines_with_their_edges():
    """Two sine segments, 3.0-3.5 s and 3.5-4.0 s: the window is both; each edge is in it to
    1e-9 s, and 2e-9 s outside is not."""
    sine = next(s for s in SHORT.force_segments if s.kind == "sine")
    halves = (dataclasses.replace(sine, end_s=3.5), dataclasses.replace(sine, start_s=3.5))
    sc = dataclasses.replace(SHORT, force_segments=halves)
    t = np.arange(SHORT.n_steps) * SHORT.control_period_s
    np.testing.assert_array_equal(
        force_window(sc, t, np.zeros_like(t)), (t >= 3.0 - 1e-9) & (t <= 4.0 + 1e-9)
    )
    edges = np.array([3.0 - 2e-9, 3.0 - 1e-9, 4.0 + 1e-9, 4.0 + 2e-9])
    assert force_window(SHORT, edges, np.zeros(4)).tolist() == [False, True, True, False]


def test_without_a_sine_the_force_figures_cover_the_non_zero_desired_force():
    ramps = tuple(s for s in SHORT.force_segments if s.kind != "sine")
    flat = dataclasses.replace(next(s for s in SHORT.force_segments if s.kind == "sine"), kind="ramp")
    sc = dataclasses.replace(SHORT, force_segments=(*ramps[:1], flat, *ramps[1:]))
    truth = synthetic_truth()
    fd = DesiredForce(sc.force_segments).values(truth["t"])
    truth["a465.force_desired"] = fd
    truth["a465.force_normal"] = fd + np.where(fd != 0, 0.5, 100.0)
    m = robot_metrics(sc, truth, "a465")
    assert m["force_rms_err_N"] == pytest.approx(0.5, rel=REL) and m["force_max_err_N"] == pytest.approx(
        0.5, rel=REL
    )


def test_a_run_cut_before_every_window_gives_nan_and_none_without_warnings():
    """0.9 s recorded: before the velocity window (1 s), the lift, the hold and the circles."""
    truth = {k: v[:900] for k, v in synthetic_truth().items()}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "Mean of empty slice" in a user's log
        m = robot_metrics(SHORT, truth, "a465")
        o = object_metrics(SHORT, truth)
        loss = loss_metrics(SHORT, truth)
    for name in ("force_rms_err_N", "force_max_err_N", "track_rms_mm", "track_max_mm"):
        assert math.isnan(m[name]), name
    assert math.isnan(m["velocity_rms_err_rad_s"]) and math.isnan(m["torque_chatter_Nm_s"])
    # the synthetic fingertips are 50 mm off outside the circle: diverged from the first row
    assert m["track_diverged_s"] == 0.0 and m["track_max_run_mm"] == pytest.approx(50.0, rel=REL)
    assert math.isnan(o["object_slip_mm"]) and o["object_held"] is False
    assert math.isnan(loss["object_creep_max_mm"]) and loss["object_lost_s"] is None
    assert loss["run_complete"] is False
