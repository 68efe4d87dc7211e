"""agents/desired.py along the whole paper scenario: q_d = IK(x_d), qdot_d, qddot_d.

Every 10 ms over 0..90 s, for both robots, the agent's JointDesired (called in time order, as the
agent calls it, so its warm start is exercised) must reproduce the fingertip path, give
derivatives that match finite differences, stay inside the joint limits, keep the elbow bent
and keep the 3x3 position Jacobian away from singularity (Assumption 1).

Measured on this model and paper.toml (sampled every 10 ms), for the record:
    smallest singular value of J: a465 0.198 m/rad, a255 0.163 m/rad (SIGMA_MIN = 0.05);
    smallest |q_elbow|: a465 83.8 deg, a255 82.4 deg;
    largest finite-difference errors: qdot_d 1.2e-9 rad/s, qddot_d 3.2e-6 rad/s^2 (at t = 70 s).
"""

import numpy as np
import pytest

from agents.desired import InverseKinematicsError, JointDesired, solve_ik
from agents.robot_model import RobotModel
from coop import models
from coop.scenario import load_scenario
from coop.scenario.task_path import TaskPath
from coop.scenarios import bundled

PAPER = load_scenario(bundled("paper"))
SAMPLE_S = 0.01
#: Assumption 1: smallest singular value of the 3x3 position Jacobian dp/dq [m/rad] along the
#: whole desired trajectory. 0.05 m/rad: at that value a 1 mm/s tip speed needs 0.02 rad/s.
SIGMA_MIN = 0.05
ELBOW_MIN_RAD = np.deg2rad(20.0)
#: IK reproduces the path [m]; Newton stops at 1e-12 m.
IK_TOL_M = 1e-9
#: Central differences in time with h = 1e-6 s. Each neighbouring IK solution is polished by one
#: more Newton step (the IK stops anywhere below 1e-12 m, which /2h would turn into ~1e-6 rad/s).
#: qdot_d: truncation O(h^2 |q'''|) ~ 1e-11, rounding ~1e-10 -> tol 1e-8 rad/s.
#: qddot_d: the path is C2 only, so at a breakpoint (sampled exactly, e.g. 20 s, 70 s) the
#: difference of qdot_d carries O(h |jump of q'''|) ~ 3e-6 (measured); elsewhere ~1e-9 -> tol
#: 1e-5 rad/s^2, against qddot_d values of O(0.1-1) rad/s^2.
H = 1e-6
QDOT_TOL = 1e-8
QDDOT_TOL = 1e-5


def _polished_ik(robot, target, seed):
    q, _ = solve_ik(robot, target, seed)
    p, J = robot.tip_jacobian(q)
    q = q + np.linalg.solve(J, target - p)
    return q, robot.tip_jacobian(q)[1]


@pytest.fixture(scope="module", params=PAPER.robot_names)
def along_path(request):
    """Per-sample results for one robot along the whole paper trajectory."""
    name = request.param
    spec = PAPER.robot(name)
    robot = RobotModel(spec.model)
    path = TaskPath(PAPER, name, models.fingertip_radius_m(spec.model))
    desired = JointDesired(robot, path, spec.R_world_base, spec.base_pos_in_world_m, spec.ik_seed_rad)
    ts = np.round(np.arange(round(PAPER.duration_s / SAMPLE_S) + 1) * SAMPLE_S, 10)
    out = {k: [] for k in ("q_d", "ik_err", "sigma_min", "qdot_err", "qddot_err", "qdot_d", "qddot_d")}
    for t in ts:
        d = desired(t)
        p, J = robot.tip_jacobian(d.q_d)
        out["q_d"].append(d.q_d)
        out["qdot_d"].append(d.qdot_d)
        out["qddot_d"].append(d.qddot_d)
        out["ik_err"].append(np.linalg.norm(p - d.x_d))
        out["sigma_min"].append(np.linalg.svd(J, compute_uv=False)[-1])
        (xp, vp_x, _), (xm, vm_x, _) = desired.to_base(*path(t + H)), desired.to_base(*path(t - H))
        qp, Jp = _polished_ik(robot, xp, d.q_d)
        qm, Jm = _polished_ik(robot, xm, d.q_d)
        out["qdot_err"].append(np.max(np.abs((qp - qm) / (2 * H) - d.qdot_d)))
        vp, vm = np.linalg.solve(Jp, vp_x), np.linalg.solve(Jm, vm_x)
        out["qddot_err"].append(np.max(np.abs((vp - vm) / (2 * H) - d.qddot_d)))
    res = {k: np.array(v) for k, v in out.items()}
    res["name"], res["robot"], res["t"] = name, robot, ts
    print(
        f"{name}: min singular value {res['sigma_min'].min():.4f} m/rad, "
        f"min |q_elbow| {np.degrees(np.abs(res['q_d'][:, 2]).min()):.2f} deg, "
        f"max FD errors qdot {res['qdot_err'].max():.3g}, qddot {res['qddot_err'].max():.3g}"
    )
    return res


def test_ik_reproduces_the_task_path(along_path):
    assert along_path["ik_err"].max() < IK_TOL_M


def test_qdot_d_is_the_derivative_of_q_d(along_path):
    assert along_path["qdot_err"].max() < QDOT_TOL
    assert np.abs(along_path["qdot_d"]).max() > 0.01  # the arm does move


def test_qddot_d_is_the_derivative_of_qdot_d(along_path):
    assert along_path["qddot_err"].max() < QDDOT_TOL
    assert np.abs(along_path["qddot_d"]).max() > 0.05


def test_joint_limits_respected(along_path):
    robot, q = along_path["robot"], along_path["q_d"]
    assert np.all(q > robot.q_lower) and np.all(q < robot.q_upper)


def test_no_singularity_assumption_1(along_path):
    assert along_path["sigma_min"].min() > SIGMA_MIN


def test_elbow_stays_bent(along_path):
    q_elbow = along_path["q_d"][:, 2]
    assert np.abs(q_elbow).min() > ELBOW_MIN_RAD
    assert np.all(np.sign(q_elbow) == np.sign(q_elbow[0]))  # never flips to the other branch


def test_unreachable_target_raises():
    robot = RobotModel("a465")
    with pytest.raises(InverseKinematicsError) as err:
        solve_ik(robot, np.array([3.0, 0.0, 0.5]), np.array([0.0, 0.4, 1.4]))
    # |target - p(q)| of the last iterate: 2.20 m, less than the target's own 3.04 m from the base
    assert 1.0 < err.value.residual_m < np.linalg.norm([3.0, 0.0, 0.5]) - 0.5
    np.testing.assert_array_equal(err.value.target, [3.0, 0.0, 0.5])
    # One sentence naming the target (to 0.1 mm) and the residual, and what to check.
    text = str(err.value)
    assert text.startswith("inverse kinematics failed for the fingertip target [3.  0.  0.5] (base"), text
    assert text.endswith(f"residual {err.value.residual_m:.3g} m: is it within reach?"), text
    err2 = InverseKinematicsError(np.array([0.123456, 0.0, 0.0]), 0.5)
    assert "target [0.1235 0.     0.    ]" in str(err2), str(err2)  # rounded to 4 digits, not 5


class _RecordingModel:
    """The A465's model, recording every configuration Newton's method evaluates."""

    def __init__(self, robot: RobotModel):
        self.robot, self.iterates = robot, []

    def tip_jacobian(self, q):
        self.iterates.append(np.array(q))
        return self.robot.tip_jacobian(q)

    def tip_position(self, q):
        return self.robot.tip_position(q)


def test_newton_steps_from_a_far_seed_are_bounded_to_0_2_rad():
    """A seed 0.85 rad from the solution: solve_ik's steps are cut to 0.2 rad (so that it
    cannot jump to the other elbow branch) and then taken whole. Measured step lengths: 0.2,
    0.2, 0.2, 0.2, 0.172, 0.0145, 1e-4, 0 rad; the end is the configuration the target came
    from, to 1e-9 rad."""
    model = _RecordingModel(RobotModel("a465"))
    seed, q_true = np.array([0.0, 0.4, 1.4]), np.array([0.6, 0.7, 0.9])
    q, _ = solve_ik(model, model.robot.tip_position(q_true), seed)
    steps = np.linalg.norm(np.diff(model.iterates, axis=0), axis=1)
    np.testing.assert_allclose(steps[:4], 0.2, rtol=0, atol=1e-12)  # cut to the bound
    assert 0.15 < steps[4] < 0.2 and np.all(steps[5:] < 0.02)  # then whole Newton steps
    np.testing.assert_allclose(q, q_true, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", PAPER.robot_names)
def test_chord_step_at_the_control_period_meets_newtons_tolerance(name, monkeypatch):
    """At T = 1 ms over the circles (30-32 s), every q_d is within Newton's 1e-12 m of x_d, and
    the chord step (last step's J^-1) serves every step but the first: Newton (solve_ik) runs
    once. A chord step that misses (a wrong J^-1) falls back to Newton, with the same tolerance."""
    import agents.desired as desired_mod

    spec = PAPER.robot(name)
    robot = RobotModel(spec.model)
    path = TaskPath(PAPER, name, models.fingertip_radius_m(spec.model))
    desired = JointDesired(robot, path, spec.R_world_base, spec.base_pos_in_world_m, spec.ik_seed_rad)
    calls = []
    monkeypatch.setattr(desired_mod, "solve_ik", lambda *a: calls.append(1) or solve_ik(*a))
    T = PAPER.control_period_s
    worst = 0.0
    for k in range(30_000, 32_000):
        d = desired(k * T)
        worst = max(worst, float(np.linalg.norm(robot.tip_position(d.q_d) - d.x_d)))
    assert worst < 1e-12 and len(calls) == 1
    desired._J_inv_last = np.zeros((3, 3))  # a chord step that does not move
    d = desired(32_000 * T)
    assert len(calls) == 2 and np.linalg.norm(robot.tip_position(d.q_d) - d.x_d) < 1e-12
