"""coop/results/metrics.py on synthetic truth dicts whose errors are known in closed form.

The short scenario's windows: force = its sine segment, 3 <= t <= 4 s; tracking = the circle,
3 <= t <= 4 s; velocity t >= 1 s; hold = [lift_end_s, put_down_start_s] = [2.8, 4.2] s; slip =
the object's position relative to the fingertips' mean over the circle, from its start (the
synthetic slip holds from 3.5 s to the circle's end, so it reads the same whether the metric
looks at every sample of the circle or once per turn). Outside each window the synthetic
errors are made large, so a wrong window shows.
Tolerances: 1e-9 relative (the values are sums of a few thousand float64 terms).
"""

import numpy as np
import pytest

from coop import models
from coop.results.metrics import OFF_STAND_M, force_window, object_metrics, robot_metrics
from coop.scenario import load_scenario, scenario_from_dict, scenario_to_dict
from coop.scenario.desired_force import DesiredForce
from coop.scenario.task_path import TaskPath
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))
REL = 1e-9
FORCE_OFFSET_N = 0.5
TIP_OFFSET_M = np.array([0.0, 0.001, 0.0])  # 1 mm
VEL_ERR = np.array([0.1, 0.2, 0.2])  # [rad/s], norm 0.3
TORQUE_PEAK_NM = 42.0


def _in(t, lo, hi):
    return (t >= lo - 1e-9) & (t <= hi + 1e-9)


def synthetic_truth(sc=SHORT):
    N, T = sc.n_steps, sc.control_period_s
    t = np.arange(N) * T
    force_win = _in(t, 3.0, 4.0)
    track_win = _in(t, sc.path.circle_start_s, sc.path.circle_end_s)
    truth = {"t": t}
    fd = DesiredForce(sc.force_segments).values(t)
    for i, spec in enumerate(sc.robots):
        R = spec.name
        x_d = TaskPath(sc, R, models.fingertip_radius_m(spec.model)).sample(t)[0]
        truth[f"{R}.force_desired"] = fd
        truth[f"{R}.force_normal"] = fd + np.where(force_win, FORCE_OFFSET_N, 100.0)
        truth[f"{R}.tip_pos_desired"] = x_d
        truth[f"{R}.tip_pos"] = x_d + np.where(track_win[:, None], TIP_OFFSET_M, [0.05, 0.0, 0.0])
        qdot = np.sin(t)[:, None] * np.array([1.0, -2.0, 0.5])
        truth[f"{R}.qdot"] = qdot
        truth[f"{R}.qdot_est"] = qdot + np.where((t >= 1.0)[:, None], VEL_ERR, 10.0)
        tau = np.cos(t)[:, None] * np.array([5.0, -3.0, 1.0])
        tau[1234, i] = -TORQUE_PEAK_NM  # the peak is of the absolute value
        truth[f"{R}.tau"] = tau
    # the object follows the grasp centre exactly (lifted 30 mm, then the circle, z >= 16 mm up)
    truth["object.pos"] = TaskPath(sc, sc.robots[0].name, 0.0).sample_grasp_centre(t)[0]
    truth["object.quat"] = np.tile([1.0, 0.0, 0.0, 0.0], (N, 1))
    return truth


def test_constant_errors_give_closed_form_values():
    truth = synthetic_truth()
    for R in SHORT.robot_names:
        m = robot_metrics(SHORT, truth, R)
        assert m["force_rms_err_N"] == pytest.approx(FORCE_OFFSET_N, rel=REL)
        assert m["force_max_err_N"] == pytest.approx(FORCE_OFFSET_N, rel=REL)
        assert m["track_rms_mm"] == pytest.approx(1.0, rel=REL)
        assert m["track_max_mm"] == pytest.approx(1.0, rel=REL)
        assert m["velocity_rms_err_rad_s"] == pytest.approx(0.3, rel=REL)
        assert m["torque_max_Nm"] == TORQUE_PEAK_NM


def test_sinusoidal_force_error_rms():
    """Error a sin(2 pi (t - 3)) sampled at 1 ms on 3..4 s inclusive: 1001 samples whose squares sum
    to 500 a^2, so RMS = a sqrt(500/1001) and max = a (at t = 3.25 s)."""
    truth = synthetic_truth()
    t, a = truth["t"], 0.8
    for R in SHORT.robot_names:
        truth[f"{R}.force_normal"] = truth[f"{R}.force_desired"] + a * np.sin(2 * np.pi * (t - 3.0))
    m = robot_metrics(SHORT, truth, "a465")
    assert m["force_rms_err_N"] == pytest.approx(a * np.sqrt(500 / 1001), rel=REL)
    assert m["force_max_err_N"] == pytest.approx(a, rel=REL)


def test_object_held_and_slip():
    truth = synthetic_truth()
    t = truth["t"]
    assert object_metrics(SHORT, truth) == {
        "object_held": True,
        "object_slip_mm": pytest.approx(0.0, abs=1e-9),
    }
    # the object moves 1.5 mm along y relative to the fingertips late in the circle
    truth["object.pos"][_in(t, 3.5, 4.0), 1] += 0.0015
    m = object_metrics(SHORT, truth)
    assert m["object_held"] is True
    assert m["object_slip_mm"] == pytest.approx(1.5, rel=REL)


def test_no_slip_when_the_object_follows_the_fingertips():
    truth = synthetic_truth()
    t = truth["t"]
    circle = _in(t, 3.0, 4.0)
    shift = np.zeros((len(t), 3))
    shift[circle, 2] = 0.005 * np.sin(2 * np.pi * (t[circle] - 3.0))
    for R in SHORT.robot_names:
        truth[f"{R}.tip_pos"] = truth[f"{R}.tip_pos"] + shift
    truth["object.pos"] = truth["object.pos"] + shift
    assert object_metrics(SHORT, truth)["object_slip_mm"] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("robot", ["a465", "a255"])
def test_not_held_when_a_force_drops_to_zero_in_the_hold_window(robot):
    truth = synthetic_truth()
    k = int(np.searchsorted(truth["t"], 3.7))
    truth[f"{robot}.force_normal"] = truth[f"{robot}.force_normal"].copy()
    truth[f"{robot}.force_normal"][k] = 0.0
    assert object_metrics(SHORT, truth)["object_held"] is False


def test_a_zero_force_outside_the_hold_window_is_fine():
    truth = synthetic_truth()
    k = int(np.searchsorted(truth["t"], 4.5))  # after put_down_start_s = 4.2
    truth["a465.force_normal"][k] = 0.0
    assert object_metrics(SHORT, truth)["object_held"] is True


def test_not_held_when_the_object_stays_on_its_stand():
    truth = synthetic_truth()
    t = truth["t"]
    z0 = SHORT.object.center_on_stand_m[2]
    truth["object.pos"][_in(t, 3.9, 4.0), 2] = z0 + OFF_STAND_M / 2  # sags onto the stand
    assert object_metrics(SHORT, truth)["object_held"] is False


def test_force_window_without_a_sine_is_the_non_zero_desired_force():
    d = scenario_to_dict(SHORT)
    d["force"]["segments"][1] = {
        "kind": "ramp",
        "start_s": 3.0,
        "end_s": 4.0,
        "value_N": 15.0,
        "slope_N_per_s": 0.0,
    }
    sc = scenario_from_dict(d)
    assert not any(s.kind == "sine" for s in sc.force_segments)
    t = np.arange(sc.n_steps) * sc.control_period_s
    fd = DesiredForce(sc.force_segments).values(t)
    np.testing.assert_array_equal(force_window(sc, t, fd), fd != 0)
    sine_window = force_window(SHORT, t, fd)
    np.testing.assert_array_equal(sine_window, _in(t, 3.0, 4.0))


def test_torque_chatter_of_a_ramp_is_its_slope():
    """tau = a t: every backward difference over T is exactly a, so the RMS of d tau/dt is ||a||
    [N m/s] (up to the rounding of t = k T)."""
    truth = synthetic_truth()
    a = np.array([3.0, -4.0, 12.0])  # ||a|| = 13 N m/s
    for R in SHORT.robot_names:
        truth[f"{R}.tau"] = truth["t"][:, None] * a
        assert robot_metrics(SHORT, truth, R)["torque_chatter_Nm_s"] == pytest.approx(13.0, rel=1e-9)


def test_torque_chatter_of_a_sine_and_its_window():
    """tau = b sin(w t) on one joint: the backward difference is (2 b / T) sin(w T / 2)
    cos(w (t - T/2)), whose RMS over whole periods is sqrt(2) (b / T) sin(w T / 2) [N m/s]; the
    window t >= 1 s covers 5 periods of w = 2 pi less one sample (1e-3 relative). A huge
    step before 1 s must not count."""
    truth = synthetic_truth()
    t, T, b, w = truth["t"], SHORT.control_period_s, 7.0, 2 * np.pi
    tau = np.zeros((len(t), 3))
    tau[:, 1] = b * np.sin(w * t)
    tau[t < 0.5, 0] = 1e6  # a step at 0.5 s, outside the window
    truth["a465.tau"] = tau
    expected = np.sqrt(2) * b / T * np.sin(w * T / 2)
    assert robot_metrics(SHORT, truth, "a465")["torque_chatter_Nm_s"] == pytest.approx(expected, rel=1e-3)
