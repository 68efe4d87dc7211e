"""The paper's controller-observer over a gap in the measurements (agents.controller.torque
with periods > 1): before its estimate the observer is carried along the desired path's change
over the skipped periods (agents.observer.Observer.skip), and the difference variant divides by
the whole gap and filters at the scenario's cut-off.

Closed forms, exact (the same float operations): q_hat and qdot_o_hat move by
q_d(k) - q_d(k - periods + 1) and qdot_d(k) - qdot_d(k - periods + 1); the difference estimate
is alpha v + (1 - alpha) (q - q_prev) / (periods T), alpha = exp(-2 pi f_c T).
Real models, real scenario ``short``, on its approach (the path moves from 0.2 s on).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.controller import ControllerObserver
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))
ROBOT = "a465"
T = SHORT.control_period_s
K0 = 500  # t = 0.5 s: the approach, free motion


@pytest.mark.parametrize("periods", [2, 4])
def test_a_gap_carries_the_observer_along_the_desired_path_before_the_estimate(periods):
    c = ControllerObserver(SHORT, ROBOT)
    q_d, qdot_d = c.time_parts.q_d, c.time_parts.qdot_d
    c.torque(K0 * T, q_d[K0])
    c.complete()
    obs = c.velocity.observer
    q_hat, qdot_o_hat = obs.q_hat.copy(), obs.qdot_o_hat.copy()
    k = K0 + periods
    c.torque(k * T, q_d[k], periods)
    first = k - periods + 1  # the grid step the skipped measurements would have started at
    np.testing.assert_array_equal(c.last.q_hat, q_hat + (q_d[k] - q_d[first]))
    np.testing.assert_array_equal(obs.qdot_o_hat, qdot_o_hat + (qdot_d[k] - qdot_d[first]))
    assert np.abs(q_d[k] - q_d[first]).max() > 1e-6  # the path moved over the gap


def test_the_difference_variant_divides_by_the_gap_and_filters_at_the_scenarios_cut_off():
    f_c = 30.0
    sc = with_overrides(SHORT, velocity="difference", difference__filter_cutoff_hz=f_c)
    c = ControllerObserver(sc, ROBOT)
    alpha = math.exp(-2 * math.pi * f_c * T)
    q_d = c.time_parts.q_d
    c.torque(K0 * T, q_d[K0])
    assert c.velocity.alpha == alpha
    v = c.last.qdot_hat.copy()
    periods = 3
    k = K0 + periods
    c.torque(k * T, q_d[k], periods)
    expected = alpha * v + (1.0 - alpha) * (q_d[k] - q_d[K0]) / (T * periods)
    np.testing.assert_allclose(c.last.qdot_hat, expected, rtol=0, atol=1e-12)


def test_the_difference_variant_without_a_cut_off_is_unfiltered():
    from agents.velocity import make_velocity_source

    source = make_velocity_source("difference", np.zeros(3), 25.0, 12.0, T)
    assert source.alpha == 0.0
    e = source.estimate(np.array([1e-3, 0.0, -2e-3]), periods=2)
    np.testing.assert_array_equal(e.qdot_hat, np.array([1e-3, 0.0, -2e-3]) / (2 * T))


def test_the_steps_output_carries_its_own_velocity_force_path_and_period():
    """StepOutput after a gap of 3 periods: qdot_o is (8), qdot_hat - Lambda z; lambda_d and
    x_d_world are the timeline's at that step; dt is the gap, 3 T."""
    c = ControllerObserver(SHORT, ROBOT)
    q_d = c.time_parts.q_d
    c.torque(K0 * T, q_d[K0])
    k = K0 + 3
    c.torque(k * T, q_d[k] + 1e-4, 3)
    out, tl = c.last, c.timeline
    np.testing.assert_array_equal(out.qdot_o, out.qdot_hat - c.Lambda * out.z)
    np.testing.assert_array_equal(out.lambda_d, tl.lambda_d[k : k + 1])
    np.testing.assert_array_equal(out.x_d_world, c.time_parts.x_d_world[k])
    assert out.dt == 3 * T
