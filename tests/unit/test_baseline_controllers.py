"""The two baselines, impedance and force_feedback, as classes: the start-up checks, the law on
the desired path against its own feedforward table, and the force loop's integral.

Real models (Pinocchio reads the same MJCF files as the plant) and the real scenario `short`;
no simulation: the measurements handed to ``step`` are chosen by the test.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.builtin_controllers import BUILT_IN
from agents.controller_loader import check, own_part
from agents.force_feedback import ForceFeedbackController
from agents.impedance import ImpedanceController
from coop.errors import ConfigError
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))


def _with(controller: str, sensor: bool, **options) -> object:
    changes: dict = {}
    for i in range(len(SHORT.robots)):
        changes[f"robots[{i}].controller"] = controller
        changes[f"robots[{i}].force_sensor"] = sensor
        for key, value in options.items():
            changes[f"robots[{i}].controller_options.{key}"] = value
    return with_overrides(SHORT, **changes)


def test_both_are_built_in_and_pass_the_start_up_check():
    assert BUILT_IN["impedance"] == "agents.impedance:ImpedanceController"
    assert BUILT_IN["force_feedback"] == "agents.force_feedback:ForceFeedbackController"
    assert check(_with("impedance", False), "a255", built_in_too=True) is ImpedanceController
    assert check(_with("force_feedback", True), "a465", built_in_too=True) is ForceFeedbackController


def test_a_controller_that_reads_a_sensor_the_robot_lacks_is_refused_in_one_sentence():
    scenario = with_overrides(
        SHORT, **{"robots[1].controller": "force_feedback", "robots[0].force_sensor": True}
    )  # the sensor is on the other robot
    with pytest.raises(ConfigError) as info:
        check(scenario, "a255")
    e = info.value
    assert e.field == "robots[1].force_sensor"
    assert "robot a255" in e.fix and "robots[1].force_sensor = true" in e.fix
    assert "\n" not in str(e)


@pytest.mark.parametrize(
    "option, value, words",
    [("stiffnes_N_m", 1.0, "unknown option stiffnes_N_m"), ("damping_N_s_m", -1.0, ">= 0"),
     ("feedforward", "full", "model, gravity")],
)  # fmt: skip
def test_a_wrong_option_names_the_field_and_the_option(option, value, words):
    with pytest.raises(ConfigError) as info:
        check(_with("impedance", False, **{option: value}), "a465", built_in_too=True)
    assert info.value.field == "robots[0].controller"
    assert words in info.value.fix and "controller_options" in info.value.fix


@pytest.mark.parametrize("feedforward", ["model", "gravity"])
def test_on_the_desired_path_the_law_is_its_feedforward_table(feedforward):
    """With no damping the velocity estimate drops out, and on the desired path (q = q_d(t),
    e = 0) the torque is the table the real-time horizon is made of: tau_ff + J_c^T f_d, in
    free motion and in contact, with the desired force fed forward."""
    robot = "a255"
    c = ImpedanceController(own_part(SHORT, robot), robot, {"damping_N_s_m": 0.0, "feedforward": feedforward})
    table = c.feedforward()
    assert table.shape == (SHORT.n_steps + 1, 3)
    T = SHORT.control_period_s
    for k in (0, 1500, 2500, 3500):  # approach, lift (15 N ramp), circle
        tau = c.step(k * T, c.table.q_d[k])
        np.testing.assert_allclose(tau, table[k], rtol=0, atol=1e-8)
    # in contact the force part is J_c^T f_d: pushing lambda_d along n
    assert c.table.lambda_d[3500] > 10.0 and np.abs(table[3500] - table[1500]).max() > 1.0


def test_the_force_loop_integrates_the_normal_force_error_clamped_and_only_in_contact():
    robot = "a465"
    opts = {"force_kp": 0.5, "force_ki": 20.0, "force_integral_limit_N": 3.0}
    c = ForceFeedbackController(own_part(_with("force_feedback", True), robot), robot, opts)
    n = c.ctx.push_direction_world
    T = SHORT.control_period_s
    k0 = 3000  # t = 3 s, in contact, lambda_d = 15 N
    lam = c.table.lambda_d[k0]
    reading = (lam - 2.0) * n  # 2 N short of the desired force
    c.step(k0 * T, c.table.q_d[k0], wrist_force_N=reading)
    assert c.diagnostics()["force_correction_N"] == pytest.approx(0.5 * 2.0 + 20.0 * 2.0 * T, rel=1e-9)
    for k in range(k0 + 1, k0 + 200):  # 2 N s of integral wanted, 3 N / 20 allowed
        c.step(k * T, c.table.q_d[k], wrist_force_N=(c.table.lambda_d[k] - 2.0) * n)
    assert c.diagnostics()["force_correction_N"] == pytest.approx(0.5 * 2.0 + 3.0, rel=1e-9)
    assert c.diagnostics()["normal_force_measured_N"] == pytest.approx(c.table.lambda_d[k0 + 199] - 2.0)
    k_free = 5500  # the return, free motion: the loop is off and its integral reset
    c.step(k_free * T, c.table.q_d[k_free], wrist_force_N=np.array([5.0, 0.0, 0.0]))
    assert c.diagnostics()["force_correction_N"] == 0.0 and c._integral_N_s == 0.0
