"""The plant's safe stop (plant/brake.py) in process: its gains, its law and its record.

The fault tests (tests/system/test_faults.py) brake inside a child ``coop plant`` process,
where a mutation tester cannot see the brake; these run it in the test's own process: the
short scenario in process up to the middle of the hold (t = 3.5 s, the box lifted and
squeezed), then :func:`plant.brake.safe_stop` as the plant process calls it after a fault.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from agents.node import initial_poses
from coop.launch.inproc import InprocExchange
from coop.scenario import load_scenario
from coop.scenarios import bundled
from plant import brake
from plant.loop import PlantLoop

SHORT = load_scenario(bundled("short"))
K0 = 3500  # t = 3.5 s: held, between lift_end (2.8 s) and put_down_start (4.2 s)
HOLD_S = 0.5
# At 3.5 s the box moves along the short scenario's circle: the brake stops it in the grip.
#: The box's displacement over the braked hold [mm]: measured 0.737.
DISPLACEMENT_MAX_MM = 0.92
#: The arms' largest joint speed in the hold [rad/s]: measured 0.179 (at the fault).
ARM_SPEED_MAX = 0.224
#: The box's largest speed in the hold [m/s]: measured 0.0618.
OBJECT_SPEED_MAX = 0.077
#: The arms' largest joint speed over the hold's last 0.1 s [rad/s]: measured 2.48e-05.
ARM_SPEED_END_MAX = 3.1e-5


# Function-scoped: a mutation tester attributes a test to the code its own call runs.
@pytest.fixture
def braked():
    loop = PlantLoop(SHORT, initial_poses(SHORT))
    loop.run(InprocExchange(SHORT), steps=K0)
    before = {n: (loop.plant.joint_positions(n).copy(), loop.plant.robot_truth(n)) for n in SHORT.robot_names}
    gains = {n: brake.brake_gains(loop.plant, n) for n in SHORT.robot_names}
    summary = brake.safe_stop(loop, K0, hold_s=HOLD_S)
    return loop, before, gains, summary


def test_gains_are_a_critically_damped_joint_at_brake_hz():
    """K_jj = w^2 M_jj and D_jj = 2 zeta w M_jj, w = 2 pi BRAKE_HZ, from MuJoCo's M(q)."""
    loop = PlantLoop(SHORT, initial_poses(SHORT))
    plant = loop.plant
    M = np.zeros((plant.model.nv, plant.model.nv))
    mujoco.mj_fullM(plant.model, plant.data, M)
    w = 2 * math.pi * brake.BRAKE_HZ
    for name in SHORT.robot_names:
        Mjj = np.diag(M)[plant.idx.robot_dof[name]]
        assert np.all(Mjj > 0)
        K, D = brake.brake_gains(plant, name)
        np.testing.assert_allclose(K, w * w * Mjj, rtol=1e-15)
        np.testing.assert_allclose(D, 2 * brake.BRAKE_ZETA * w * Mjj, rtol=1e-15)
        K2, D2 = brake.brake_gains(plant, name, hz=2 * brake.BRAKE_HZ, zeta=0.5)
        np.testing.assert_allclose(K2, 4 * K, rtol=1e-14)
        np.testing.assert_allclose(D2, D, rtol=1e-14)  # 2 * 0.5 * (2 w) = 2 w


def test_first_braked_torque_is_the_held_torque_minus_damping(braked):
    """At k0, q = q_f, so tau = tau_f - D qdot (within the actuator range)."""
    loop, before, gains, _ = braked
    truth = loop.recorder.truth()
    for name in SHORT.robot_names:
        q_f, tr = before[name]
        K, D = gains[name]
        tau_f = truth[f"{name}.tau"][K0 - 1]  # the torque applied at the fault
        expected = tau_f + K * (q_f - tr.q) - D * tr.qdot
        np.testing.assert_allclose(truth[f"{name}.tau"][K0], expected, rtol=1e-12, atol=1e-12)
        assert np.abs(tau_f).max() > 1.0  # a real holding torque, not zeros
        # every braked row: tau_k = tau_f + K (q_f - q_k) - D qdot_k, the state of row k
        q, qdot = truth[f"{name}.q"][K0:], truth[f"{name}.qdot"][K0:]
        law = tau_f + K * (q_f - q) - D * qdot
        np.testing.assert_allclose(truth[f"{name}.tau"][K0:], law, rtol=1e-12, atol=1e-12)
        assert np.abs(K * (q_f - q)).max() > 1e-3  # the stiffness term is at work, not only D


def test_hold_is_recorded_with_nan_estimates_and_summarised(braked):
    loop, _, _, summary = braked
    T = SHORT.control_period_s
    steps = round(HOLD_S / T)
    assert loop.recorder.rows == K0 + steps
    truth = loop.recorder.truth()
    for name in SHORT.robot_names:
        assert np.isnan(truth[f"{name}.qdot_est"][K0:]).all()
        assert np.isfinite(truth[f"{name}.qdot_est"][:K0]).all()
        assert np.isnan(truth[f"{name}.q_d"][K0:]).all()  # no agent, no desired pose
        assert np.isfinite(truth[f"{name}.q_d"][:K0]).all()
        assert np.isfinite(truth[f"{name}.tau"][K0:]).all()
        # the plant measures its own joints in the stop: q_measured is the true q, not NaN
        np.testing.assert_array_equal(truth[f"{name}.q_measured"][K0:], truth[f"{name}.q"][K0:])
    assert summary["steps"] == steps
    assert summary["start_s"] == pytest.approx(K0 * T, rel=1e-12)
    assert summary["hold_s"] == pytest.approx(steps * T, rel=1e-12)
    pos = truth["object.pos"]
    # from the pose at the fault (row K0) to the pose after the hold's last step (the record's
    # last row is one step earlier): the same arithmetic, so to rounding. Measured 0.737 mm and
    # -0.353 mm: a 0.1 % error in the mm scale (7e-4 mm) fails rel=1e-12.
    pos_end, _ = loop.plant.object_pose()
    moved = float(np.linalg.norm(pos_end - pos[K0]) * 1e3)
    assert summary["object_displacement_mm"] == pytest.approx(moved, rel=1e-12)
    assert summary["object_displacement_mm"] < DISPLACEMENT_MAX_MM, summary
    assert summary["arm_speed_max_rad_s"] < ARM_SPEED_MAX, summary
    assert 0.8 * OBJECT_SPEED_MAX / 1.25 < summary["object_speed_max_m_s"] < OBJECT_SPEED_MAX, summary
    assert 0.8 * ARM_SPEED_MAX / 1.25 < summary["arm_speed_max_rad_s"], summary
    drop = float((pos[K0][2] - pos_end[2]) * 1e3)
    assert summary["object_drop_mm"] == pytest.approx(drop, rel=1e-12)
    assert abs(summary["object_drop_mm"]) > 0.1  # measured -0.353: the box rose in the stop
    for name in SHORT.robot_names:  # the brake stops every motion
        assert np.abs(truth[f"{name}.qdot"][K0]).max() > 0.05  # it was moving at the fault
        assert np.abs(truth[f"{name}.qdot"][-100:]).max() < ARM_SPEED_END_MAX


def test_hold_is_cut_at_the_scenarios_end():
    loop = PlantLoop(SHORT, initial_poses(SHORT))
    loop.run(InprocExchange(SHORT), steps=SHORT.n_steps - 10)
    summary = brake.safe_stop(loop, SHORT.n_steps - 10, hold_s=1.0)
    assert summary["steps"] == 10 and loop.recorder.rows == SHORT.n_steps
    # a stop after the last step brakes nothing (and writes no row past the record's end)
    after = brake.safe_stop(loop, SHORT.n_steps, hold_s=1.0)
    assert after["steps"] == 0 and after["hold_s"] == 0.0 and loop.recorder.rows == SHORT.n_steps


def test_object_speed_is_the_free_joints_linear_velocity():
    """|v| over the free joint's 3 linear velocities; its 3 angular ones do not count."""
    plant = PlantLoop(SHORT, initial_poses(SHORT)).plant
    jnt = int(np.flatnonzero(plant.model.jnt_type == mujoco.mjtJoint.mjJNT_FREE)[0])
    adr = int(plant.model.jnt_dofadr[jnt])
    plant.data.qvel[adr : adr + 6] = [0.3, 0.0, -0.4, 7.0, 11.0, 13.0]
    assert brake.object_speed(plant) == pytest.approx(0.5, rel=1e-15)
