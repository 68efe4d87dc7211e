"""The ``force_feedback`` baseline's force loop, term by term: the integral over skipped
periods, its clamp when k_i is small or zero, and the sentence of a missing reading.

Real models and the real scenario ``short`` with the wrist sensor on; no simulation: the
measured q and wrist readings are chosen by the test (the desired path, and a normal force
short of lambda_d by a known amount).
"""

from __future__ import annotations

import pytest

from agents.controller_loader import own_part
from agents.force_feedback import ForceFeedbackController
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))
ROBOT = "a465"
T = SHORT.control_period_s
K0 = 3000  # t = 3 s, in contact, lambda_d = 15 N
SENSED = with_overrides(SHORT, **{"robots[0].force_sensor": True})


def make(**options) -> ForceFeedbackController:
    return ForceFeedbackController(own_part(SENSED, ROBOT), ROBOT, options)


def short_by(c: ForceFeedbackController, k: int, error_N: float, periods: int = 1) -> dict:
    """One step at t_k on the desired path with a reading error_N [N] short of lambda_d."""
    n = c.ctx.push_direction_world
    c.step(k * T, c.table.q_d[k], periods, wrist_force_N=(c.table.lambda_d[k] - error_N) * n)
    return c.diagnostics()


def test_the_integral_counts_every_skipped_period():
    c = make(force_kp=0.5, force_ki=20.0)
    d = short_by(c, K0, 2.0, periods=3)  # I = 2 N x 3 T
    assert c._integral_N_s == pytest.approx(2.0 * 3 * T, rel=1e-12)
    assert d["force_correction_N"] == pytest.approx(0.5 * 2.0 + 20.0 * 2.0 * 3 * T, rel=1e-12)
    assert d["normal_force_measured_N"] == pytest.approx(15.0 - 2.0, rel=1e-12)


def test_a_small_integral_gain_still_integrates_up_to_its_limit():
    c = make(force_kp=0.0, force_ki=0.5, force_integral_limit_N=3.0)  # |I| <= 3 / 0.5 = 6 N s
    for i in range(4):
        d = short_by(c, K0 + i, 1000.0)  # 1 N s a step: 4 N s, under the limit
    assert c._integral_N_s == pytest.approx(4 * 1000.0 * T, rel=1e-12)
    assert d["force_correction_N"] == pytest.approx(0.5 * 4.0, rel=1e-12)
    for i in range(4, 10):
        d = short_by(c, K0 + i, 1000.0)
    assert c._integral_N_s == 6.0 and d["force_correction_N"] == 3.0


def test_no_integral_gain_is_a_proportional_loop_with_no_integral():
    c = make(force_kp=0.5, force_ki=0.0)
    for i in range(5):
        d = short_by(c, K0 + i, 2.0)
    assert c._integral_N_s == 0.0 and d["force_correction_N"] == 0.5 * 2.0


def test_a_step_without_the_reading_says_which_one():
    c = make()
    with pytest.raises(ValueError) as info:
        c.step(0.0, c.table.q_d[0])
    assert str(info.value) == "force_feedback needs the wrist force reading (wrist_force_N) at every step"
    with pytest.raises(AssertionError, match=r"^diagnostics\(\) before the first step$"):
        c.diagnostics()
