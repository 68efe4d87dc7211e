"""agents/robot_model.py: fingertip Jacobian, its time variation and the inertia matrix H(q)."""

import mujoco
import numpy as np
import pytest

from agents.robot_model import RobotModel
from coop import models

ROBOTS = ("a465", "a255", "panda")
N_SAMPLES = 30
#: Central differences with h = 1e-6 [rad or s]: truncation O(h^2) ~ 1e-12 (the arm is ~1 m),
#: rounding O(eps / h) ~ 1e-10; tolerance 1e-8 [m/rad] for J and 1e-7 [m/(rad s)] for dJ/dt
#: (J itself has rounding ~1e-16, divided by h).
H = 1e-6
J_TOL = 1e-8
JDOT_TOL = 1e-7
#: H(q) against MuJoCo's mj_fullM [kg m^2]: same model, same arithmetic, so rounding only.
INERTIA_TOL = 1e-12


@pytest.fixture(scope="module", params=ROBOTS)
def name(request):
    return request.param


@pytest.fixture(scope="module")
def robot(name):
    return RobotModel(name)


def _samples(robot, seed):
    rng = np.random.default_rng(seed)
    for _ in range(N_SAMPLES):
        yield rng.uniform(robot.q_lower, robot.q_upper), rng.normal(0.0, 1.5, robot.n)


def test_tip_jacobian_against_finite_differences(robot):
    for q, _ in _samples(robot, 1):
        p, J = robot.tip_jacobian(q)
        np.testing.assert_array_equal(p, robot.tip_position(q))
        fd = np.empty((3, robot.n))
        for k in range(robot.n):
            e = np.zeros(robot.n)
            e[k] = H
            fd[:, k] = (robot.tip_position(q + e) - robot.tip_position(q - e)) / (2 * H)
        np.testing.assert_allclose(J, fd, atol=J_TOL)


def test_jacobian_rate_against_finite_differences(robot):
    """dJ/dt along v = d/dt J(q + t v) at t = 0 (central difference in t)."""
    for q, v in _samples(robot, 2):
        p, J, Jdot = robot.tip_jacobian_and_rate(q, v)
        np.testing.assert_array_equal(J, robot.tip_jacobian(q)[1])
        np.testing.assert_array_equal(p, robot.tip_position(q))
        fd = (robot.tip_jacobian(q + H * v)[1] - robot.tip_jacobian(q - H * v)[1]) / (2 * H)
        np.testing.assert_allclose(Jdot, fd, atol=JDOT_TOL)
        assert np.max(np.abs(Jdot)) > 1e-3  # not the zeros of a missing TimeVariation call


def test_inertia_is_spd_and_equals_mujoco_full_mass_matrix(name, robot):
    m = mujoco.MjModel.from_xml_path(str(models.model_path(name)))
    d = mujoco.MjData(m)
    M = np.zeros((m.nv, m.nv))
    for q, _ in _samples(robot, 3):
        H_q = robot.inertia(q)
        np.testing.assert_array_equal(H_q, H_q.T)
        assert np.linalg.eigvalsh(H_q).min() > 0
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        np.testing.assert_allclose(H_q, M, atol=INERTIA_TOL)
        # H a = RNEA(q, 0, a) - g(q)
        a = np.resize([0.4, -1.1, 2.0], robot.n)
        zero = np.zeros(robot.n)
        np.testing.assert_allclose(
            H_q @ a, robot.inverse_dynamics(q, zero, a) - robot.inverse_dynamics(q, zero, zero), atol=1e-10
        )


def test_tip_velocity_product_is_jacobian_rate_times_v(robot):
    """dJ/dt(q, v) v from Pinocchio's classical tip acceleration at a = 0 equals
    tip_jacobian_and_rate's dJ/dt @ v to 3e-13 m/s^2 (measured 4.4e-15 on a465, 1.8e-15 on a255,
    1.7e-13 on the Panda, whose 7 joints give accelerations of 10 m/s^2 and more here)."""
    for q, v in _samples(robot, 3):
        _, _, Jdot = robot.tip_jacobian_and_rate(q, v)
        got = robot.tip_velocity_product(q, v)
        np.testing.assert_allclose(got, Jdot @ v, rtol=0, atol=3e-13)
        assert np.abs(got).max() > 1e-3


@pytest.mark.parametrize("scale", [2.0, 0.5])
def test_mass_scale_scales_every_mass_and_inertia(scale):
    """A model error of ``mass_scale`` k: every body's mass and rotational inertia times k,
    up to rounding (1e-12 relative); 2.0 included, since a test of only 1.2 would not tell
    ``!= 1.0`` from ``!= 2.0``. (Not H(q) itself: the rotors' armature is not a body's.)"""
    base, scaled = RobotModel("a465"), RobotModel("a465", mass_scale=scale)
    for a, b in zip(base.model.inertias, scaled.model.inertias, strict=True):
        assert b.mass == pytest.approx(scale * a.mass, rel=1e-12)
        np.testing.assert_allclose(b.inertia, scale * a.inertia, rtol=1e-12)
