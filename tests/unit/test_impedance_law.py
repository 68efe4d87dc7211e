"""The ``impedance`` baseline's law against its closed form, off the desired path, with every
term alive: the position and velocity errors, the filtered difference over skipped periods,
the desired normal and tangential force at the contact point, a force loop's extra normal
force and the posture in the null space of a 7-joint arm; its diagnostics, its feedforward
table and its options.

Real models (Pinocchio) and the real scenario ``panda_a465_short`` (its Panda, n = 7, with the
weight share of force.tangential); no simulation: the measured q handed to the law is chosen
by the test. The closed form is computed here from the model's kinematics and dynamics, the
scenario's desired path and force (agents.robot_context) and NumPy's pseudo-inverse.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents import impedance
from agents.batch_kinematics import NotASerialRevoluteChain
from agents.controller_loader import own_part
from agents.impedance import DEFAULTS, ImpedanceController, read_options
from agents.law import contact_point_jacobian
from coop.scenario import load_scenario
from coop.scenarios import bundled

PANDA = load_scenario(bundled("panda_a465_short"))
ROBOT = "panda"
T = PANDA.control_period_s
#: Gains away from the defaults, so that each option is seen to reach its term.
OPTS = {
    "stiffness_N_m": 3000.0,
    "damping_N_s_m": 40.0,
    "velocity_cutoff_hz": 30.0,
    "posture_stiffness_Nm_rad": 15.0,
    "posture_damping_Nms_rad": 3.0,
}
K_CIRCLE = 3500  # t = 3.5 s: in contact, on the circle (xdot_d != 0), lambda_d = 15 N


def make(**options) -> ImpedanceController:
    return ImpedanceController(own_part(PANDA, ROBOT), ROBOT, {**OPTS, **options})


def closed_form(c: ImpedanceController, k: int, q, v, extra_N: float, model_ff: bool = True):
    """tau of the module docstring at t_k, and F, e, f_d (the row's, without the extra)."""
    ctx, tb = c.ctx, c.table
    t = k * T
    x_d, xdot_d, _ = ctx.desired_tip_base(t)
    q_d, qdot_d, qddot_d = ctx.desired_joints(t)
    n = ctx.push_direction_base
    f_d = ctx.desired_force_N(t) * n + ctx.R_world_base.T @ ctx.desired_tangential_force_world_N(t)
    p, J, J_w = c.model.tip_jacobians(q)
    e = x_d - p
    F = OPTS["stiffness_N_m"] * e + OPTS["damping_N_s_m"] * (xdot_d - J @ v)
    tau_ff = c.model.inverse_dynamics(q, qdot_d, qddot_d) if model_ff else ctx.gravity_torque_Nm(q)
    J_c = contact_point_jacobian(J, J_w, ctx.fingertip_radius_m * n)
    null = np.eye(c.n) - np.linalg.pinv(J) @ J
    posture = OPTS["posture_stiffness_Nm_rad"] * (q_d - q) + OPTS["posture_damping_Nms_rad"] * (qdot_d - v)
    assert np.abs(tb.f_d[k] - f_d).max() < 1e-12  # the table's row is the scenario's force
    tau = tau_ff + J.T @ F + J_c.T @ (f_d + extra_N * n) + null @ posture
    return tau, F, e, f_d


def two_steps(c: ImpedanceController, k: int, periods: int, extra_N: float):
    """Two measurements off the desired path, ``periods`` apart; the second's torque, its q and
    the filtered difference v it should see (the first sees v = 0: at rest)."""
    rng = np.random.default_rng(7)
    q_a = c.table.q_d[k - periods] + rng.uniform(-2e-3, 2e-3, c.n)
    q_b = c.table.q_d[k] + rng.uniform(-2e-3, 2e-3, c.n)
    c.torque((k - periods) * T, q_a, 1, 0.0)
    tau = c.torque(k * T, q_b, periods, extra_N)
    a = np.exp(-2 * np.pi * OPTS["velocity_cutoff_hz"] * T)
    v = (1 - a) * (q_b - q_a) / (periods * T)
    return tau, q_b, v, q_a


@pytest.mark.parametrize("feedforward", ["model", "gravity"])
def test_the_torque_off_the_path_is_the_closed_form_with_every_term(feedforward):
    c = make(feedforward=feedforward)
    tau, q, v, _ = two_steps(c, K_CIRCLE, periods=2, extra_N=1.0)
    want, F, _, f_d = closed_form(c, K_CIRCLE, q, v, 1.0, model_ff=feedforward == "model")
    np.testing.assert_allclose(c.recorded()[0], v, rtol=1e-12, atol=0)
    # every term matters at this size (measured, N m): |J^T F| 2.1, the posture's stiffness
    # 0.015 and damping 0.45 in the null space, f_td's moment about the centre 0.0074; the
    # closed form agrees to 1.1e-16 N m (measured; |tau| <= 28 N m, whose rounding is 4e-15)
    assert np.abs(F).max() > 1.0 and np.abs(f_d[1:]).max() > 0.4
    np.testing.assert_allclose(tau, want, rtol=0, atol=1e-13)


def test_no_extra_force_is_the_rows_force_and_the_step_is_one_period():
    c = make()
    tau, q, v, q_first = two_steps(c, K_CIRCLE, periods=1, extra_N=0.0)
    np.testing.assert_allclose(tau, closed_form(c, K_CIRCLE, q, v, 0.0)[0], rtol=0, atol=1e-13)
    # step() is torque() with periods = 1 and no extra force
    d = make()
    d.step((K_CIRCLE - 1) * T, q_first)
    np.testing.assert_array_equal(d.step(K_CIRCLE * T, q), tau)


def test_diagnostics_are_the_error_and_the_commanded_normal_force():
    c = make()
    with pytest.raises(AssertionError, match=r"^diagnostics\(\) before the first step$"):
        c.diagnostics()
    _, q, v, _ = two_steps(c, K_CIRCLE, periods=1, extra_N=0.0)
    _, F, e, f_d = closed_form(c, K_CIRCLE, q, v, 0.0)
    d = c.diagnostics()
    assert sorted(d) == ["lambda_d_N", "normal_force_cmd_N", "tip_error_mm"]
    np.testing.assert_allclose(d["tip_error_mm"], 1000.0 * (c.ctx.R_world_base @ e), rtol=1e-12)
    n = c.ctx.push_direction_base
    # lambda_d = 15 N plus the impedance's own force along n (measured 15 + 1.2 N)
    assert d["normal_force_cmd_N"] == pytest.approx(float(n @ (F + f_d)), rel=1e-12)
    assert abs(float(n @ F)) > 0.1
    assert d["lambda_d_N"] == c.table.lambda_d[K_CIRCLE] == 15.0
    assert np.array_equal(c.recorded()[1], c.table.q_d[K_CIRCLE])


@pytest.mark.parametrize("feedforward", ["model", "gravity"])
def test_on_the_desired_path_the_law_is_its_feedforward_table_with_the_tangential_share(feedforward):
    """On q = q_d, with no damping (the velocity estimate drops out) the torque is the table
    the real-time horizon is made of: tau_ff + J_c^T f_d, here with the weight share f_td
    acting at the contact point."""
    c = make(feedforward=feedforward, damping_N_s_m=0.0, posture_damping_Nms_rad=0.0)
    table = c.feedforward()
    assert table.shape == (PANDA.n_steps + 1, c.n)
    for k in (0, 2500, K_CIRCLE, 5500):  # approach, lift, circle, return
        # 9.5e-10 N m apart (measured): k times the inverse kinematics' residual in p(q_d) - x_d
        np.testing.assert_allclose(c.step(k * T, c.table.q_d[k]), table[k], rtol=0, atol=1.2e-9)


def test_the_feedforward_of_a_model_that_is_not_a_serial_chain_is_the_same(monkeypatch):
    """The per-row fallback (Pinocchio at each row) for a model the batch kinematics refuses:
    the stand-in below is what BatchKinematics does with such a model."""
    c = make()
    batch = c.feedforward()

    class Refuses:
        def __init__(self, model):
            raise NotASerialRevoluteChain("a stand-in for a model that is not a serial revolute chain")

    monkeypatch.setattr(impedance, "BatchKinematics", Refuses)
    # the same Jacobians by another route: 1.6e-13 N m apart (measured)
    np.testing.assert_allclose(c.feedforward(), batch, rtol=0, atol=2e-13)


def test_options_are_read_as_floats_and_every_wrong_one_is_named():
    assert type(read_options({"stiffness_N_m": 3000}, DEFAULTS)["stiffness_N_m"]) is float
    assert read_options({"feedforward": "gravity"}, DEFAULTS)["feedforward"] == "gravity"
    with pytest.raises(ValueError) as info:
        read_options({"b_x": 1.0, "a_x": 1.0}, DEFAULTS)
    assert str(info.value) == (
        "unknown option a_x, b_x; the options are stiffness_N_m, damping_N_s_m, velocity_cutoff_hz, "
        "feedforward, posture_stiffness_Nm_rad, posture_damping_Nms_rad"
    )
    for value in (True, "3", -1.0, float("nan")):
        with pytest.raises(ValueError) as info:
            read_options({"damping_N_s_m": value}, DEFAULTS)
        assert str(info.value) == f"option damping_N_s_m = {value!r}: write a number >= 0"
    with pytest.raises(ValueError) as info:
        read_options({"feedforward": "full"}, DEFAULTS)
    assert str(info.value) == "option feedforward = 'full': use one of model, gravity"


class _FourJointArm:
    """Stands in for a 4-joint arm's model (no bundled arm has 4 joints: 3 and 7): the Panda's
    first four joints, the other three held at ``q_rest``; its Jacobians are the Panda's first
    four columns, its inverse dynamics the Panda's first four torques."""

    def __init__(self, panda, q_rest):
        self.panda, self.q_rest = panda, np.asarray(q_rest, dtype=float)

    def _seven(self, q4):
        return np.concatenate((q4, self.q_rest))

    def tip_jacobians(self, q4):
        p, J, J_w = self.panda.tip_jacobians(self._seven(q4))
        return p, J[:, :4], J_w[:, :4]

    def inverse_dynamics(self, q4, v4, a4):
        at_rest = np.zeros(3)  # the three held joints
        return self.panda.inverse_dynamics(self._seven(q4), np.r_[v4, at_rest], np.r_[a4, at_rest])[:4]


class _FourJointTable:
    """Stands in for the 4-joint arm's DesiredTable: the Panda's rows cut to four joints."""

    def __init__(self, table):
        self.table, self.normal = table, table.normal

    def __call__(self, t):
        row = self.table(t)
        return row._replace(q_d=row.q_d[:4], qdot_d=row.qdot_d[:4], qddot_d=row.qddot_d[:4])


def test_an_arm_of_four_joints_holds_its_posture_in_the_null_space():
    """n = 4 > 3: one redundant joint, and the posture term acts in J's null space (rank 1).
    The first step (v = 0, at rest) against the closed form: the posture's share measured
    0.079 N m, the closed form agrees to 0.0 N m (measured; tolerance 1e-13)."""
    c = make()
    q_rest = c.table.q_d[K_CIRCLE][4:]
    c.n, c._zero = 4, np.zeros(4)
    c.model, c.table = _FourJointArm(c.model, q_rest), _FourJointTable(c.table)
    row = c.table(K_CIRCLE * T)
    q = row.q_d + np.array([2e-2, -1.5e-2, 1e-2, 2.5e-2])
    tau = c.torque(K_CIRCLE * T, q, 1, 0.0)
    p, J, J_w = c.model.tip_jacobians(q)
    F = OPTS["stiffness_N_m"] * (row.x_d - p) + OPTS["damping_N_s_m"] * row.xdot_d
    J_c = contact_point_jacobian(J, J_w, c.ctx.fingertip_radius_m * c.ctx.push_direction_base)
    null = np.eye(4) - np.linalg.pinv(J) @ J
    K_q, D_q = OPTS["posture_stiffness_Nm_rad"], OPTS["posture_damping_Nms_rad"]
    posture = null @ (K_q * (row.q_d - q) + D_q * row.qdot_d)
    want = c.model.inverse_dynamics(q, row.qdot_d, row.qddot_d) + J.T @ F + J_c.T @ row.f_d + posture
    assert np.abs(posture).max() > 0.06
    np.testing.assert_allclose(tau, want, rtol=0, atol=1e-13)
