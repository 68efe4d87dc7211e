"""The robot model files (coop/models/*.xml): one MJCF file read by MuJoCo and by Pinocchio.

Checks that the two readers agree on the dynamics (1) and on the fingertip kinematics, and that
the file itself is complete (explicit inertials, the documented masses, limits and fingertip).
"""

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from agents.robot_model import RobotModel
from coop import models

ROBOTS = ("a465", "a255")
N_SAMPLES = 50
#: Agreement of RNEA + D qdot with mj_inverse [N m]: both evaluate the same rigid-body model in
#: double precision; the issue asks for 1e-9 (about 1e-14 is measured).
TORQUE_TOL_NM = 1e-9
#: Agreement of the tip frame with MuJoCo's `tip` site [m] (about 5e-16 is measured).
TIP_TOL_M = 1e-12
#: Total masses [kg]: the a255's 17 kg is CRS's figure (issue 2); the a465's 30 kg is the sum of
#: the estimates in its file (base 12.5, waist 7, upper arm 6, forearm 4, tool 0.5).
TOTAL_MASS_KG = {"a465": 30.0, "a255": 17.0}
#: The a465's public joint limits (issue 2): +-175, +-90, +-110 deg; the file writes them in
#: radians to 4 decimals, hence the 1e-4 rad tolerance.
A465_LIMITS_DEG = (175.0, 90.0, 110.0)


def _mujoco(name):
    m = mujoco.MjModel.from_xml_path(str(models.model_path(name)))
    return m, mujoco.MjData(m)


def _xml(name):
    return ET.parse(models.model_path(name)).getroot()


def _random_states(robot, seed, n=N_SAMPLES):
    """Seeded (q, qdot, qddot) with q strictly inside the joint limits (no limit constraint)."""
    rng = np.random.default_rng(seed)
    margin = 0.05  # [rad] keeps MuJoCo's joint-limit constraints inactive in mj_inverse
    for _ in range(n):
        q = rng.uniform(robot.q_lower + margin, robot.q_upper - margin)
        yield q, rng.normal(0.0, 2.0, robot.n), rng.normal(0.0, 10.0, robot.n)


@pytest.fixture(scope="module", params=ROBOTS)
def name(request):
    return request.param


def test_inverse_dynamics_equals_mj_inverse(name):
    robot = RobotModel(name)
    m, d = _mujoco(name)
    worst = 0.0
    for q, v, a in _random_states(robot, seed=ROBOTS.index(name)):
        d.qpos[:], d.qvel[:], d.qacc[:] = q, v, a
        mujoco.mj_inverse(m, d)
        tau = robot.inverse_dynamics(q, v, a)
        worst = max(worst, float(np.max(np.abs(tau - d.qfrc_inverse))))
    assert worst < TORQUE_TOL_NM


def test_armature_and_damping_are_read(name):
    """Armature and D are non-zero and read alike, so the comparison above covers them."""
    robot = RobotModel(name)
    m, _ = _mujoco(name)
    np.testing.assert_array_equal(robot.damping, m.dof_damping)
    np.testing.assert_array_equal(robot.model.armature, m.dof_armature)
    assert np.all(robot.damping > 0) and np.all(robot.model.armature > 0)
    # D qdot is in inverse_dynamics: pinocchio's bare RNEA lacks exactly that term.
    q, v, a = np.zeros(robot.n), np.array([0.3, -0.2, 0.5]), np.zeros(robot.n)
    bare = pin.rnea(robot.model, robot.data, q, v, a)
    np.testing.assert_allclose(robot.inverse_dynamics(q, v, a) - bare, m.dof_damping * v, atol=1e-12)


def test_every_body_has_an_explicit_inertial(name):
    bodies = list(_xml(name).iter("body"))
    assert len(bodies) == 5  # base, waist, upper_arm, forearm, tool
    missing = [b.get("name") for b in bodies if b.find("inertial") is None]
    assert missing == []


def test_total_mass(name):
    m, _ = _mujoco(name)
    xml_total = sum(float(b.find("inertial").get("mass")) for b in _xml(name).iter("body"))
    assert xml_total == pytest.approx(TOTAL_MASS_KG[name], abs=1e-12)
    assert float(np.sum(m.body_mass)) == pytest.approx(TOTAL_MASS_KG[name], abs=1e-12)
    # Pinocchio: the moving links' masses equal MuJoCo's (a body read as massless would show).
    robot = RobotModel(name)
    moving_pin = sum(robot.model.inertias[j].mass for j in range(1, robot.model.njoints))
    moving_mj = float(m.body_mass[m.jnt_bodyid[0] :].sum())  # waist, upper arm, forearm, tool
    assert moving_pin == pytest.approx(moving_mj, abs=1e-12)


def test_tip_frame_equals_mujoco_tip_site(name):
    robot = RobotModel(name)
    m, d = _mujoco(name)
    site = m.site(models.TIP_SITE).id
    worst = 0.0
    for q, _, _ in _random_states(robot, seed=10 + ROBOTS.index(name)):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        worst = max(worst, float(np.max(np.abs(robot.tip_position(q) - d.site_xpos[site]))))
    assert worst < TIP_TOL_M


def test_fingertip_radius_reads_the_sphere(name):
    m, _ = _mujoco(name)
    g = m.geom(models.FINGERTIP_GEOM)
    assert int(g.type[0]) == int(mujoco.mjtGeom.mjGEOM_SPHERE)
    assert models.fingertip_radius_m(name) == float(g.size[0]) > 0
    # the tip site sits at the sphere's centre
    np.testing.assert_array_equal(m.site(models.TIP_SITE).pos, g.pos)


def test_joint_limits_match_the_xml(name):
    robot = RobotModel(name)
    m, _ = _mujoco(name)
    ranges = np.array([[float(x) for x in j.get("range").split()] for j in _xml(name).iter("joint")])
    assert ranges.shape == (3, 2)
    np.testing.assert_array_equal(robot.q_lower, ranges[:, 0])
    np.testing.assert_array_equal(robot.q_upper, ranges[:, 1])
    np.testing.assert_array_equal(m.jnt_range, ranges)
    assert np.all(m.jnt_limited == 1)
    if name == "a465":
        np.testing.assert_allclose(robot.q_upper, np.deg2rad(A465_LIMITS_DEG), atol=1e-4)
        np.testing.assert_allclose(robot.q_lower, -np.deg2rad(A465_LIMITS_DEG), atol=1e-4)


def test_unknown_model_is_a_config_error():
    from coop.errors import ConfigError

    with pytest.raises(ConfigError):
        models.model_path("a999")
    assert set(ROBOTS) <= set(models.available())
