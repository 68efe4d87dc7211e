"""The desired joint path of a redundant arm (agents/redundancy.py, agents/desired.py): the
7-joint Panda's q_d, qdot_d, qddot_d along a fingertip circle, checked against the fingertip
task, the posture constraints and finite differences."""

import math

import numpy as np
import pytest

from agents.desired import JointDesired, JointLimitError, solve_ik
from agents.redundancy import PostureConstraint, PostureError
from agents.robot_model import RobotModel

#: The Panda's "ready" posture, rotated a little off its symmetric values so that no test
#: relies on a symmetry [rad].
Q_S = np.array([0.05, -0.35, -0.04, -2.2, 0.03, 1.95, 0.7])
H_S = 1e-4  # finite-difference step in time [s]


@pytest.fixture(scope="module")
def panda():
    return RobotModel("panda")


def _circle(p0, radius=0.02, omega=2 * math.pi):
    """A fingertip circle in the base frame's y-z plane through p0: t -> (x, xdot, xddot)."""

    def path(t):
        c, s = math.cos(omega * t), math.sin(omega * t)
        x = p0 + radius * np.array([0.0, s, c - 1.0])
        xd = radius * omega * np.array([0.0, c, -s])
        xdd = -radius * omega**2 * np.array([0.0, s, c])
        return x, xd, xdd

    return path


def _desired(panda):
    p0 = panda.tip_position(Q_S)
    return JointDesired(panda, _circle(p0), np.eye(3), np.zeros(3), Q_S)


def test_the_constraints_span_the_null_space_of_J_at_the_posture(panda):
    """A (4 x 7) has orthonormal rows and J(q_s) A^T = 0 (SVD: measured 1e-16; tolerance 1e-12)."""
    c = PostureConstraint(panda, Q_S)
    assert c.A.shape == (4, 7) and c.r == 4
    np.testing.assert_allclose(c.A @ c.A.T, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(panda.tip_jacobian(Q_S)[1] @ c.A.T, 0.0, atol=1e-12)


def test_a_3_joint_arm_has_no_constraint_and_its_values_pass_through():
    c = PostureConstraint(RobotModel("a465"), [0.0, 0.4, 1.4])
    e, J, v = np.ones(3), np.eye(3), np.arange(3.0)
    assert c.r == 0 and c.error(e, np.zeros(3)) is e and c.jacobian(J) is J and c.task_rhs(v) is v


class _SingularArm:
    """Stands in for a RobotModel whose J(q_s) has rank 2 (a 7-joint arm whose every joint
    moves the fingertip in one plane): the Panda reaches no such posture inside its limits."""

    n = 7

    def tip_jacobian(self, q):
        J = np.zeros((3, 7))
        J[0], J[1] = 1.0, np.arange(7.0)
        return np.zeros(3), J


def test_a_singular_posture_is_refused_with_the_field_to_change():
    with pytest.raises(PostureError, match="ik_seed_rad .* is singular"):
        PostureConstraint(_SingularArm(), np.zeros(7))


def test_the_singular_posture_sentence_gives_the_posture_to_4_digits_and_the_smallest_value():
    """The whole sentence: q_s rounded to 4 digits (0.123456 -> 0.1235), and J's smallest
    singular value (0 here; the other two are 9.80 and 1.43 m/rad)."""
    q_s = np.array([0.123456, -0.5, 0.25, -2.0, 0.0, 1.5, 0.654321])
    with pytest.raises(PostureError) as err:
        PostureConstraint(_SingularArm(), q_s)
    assert str(err.value) == (
        "the posture ik_seed_rad = [0.1235, -0.5, 0.25, -2.0, 0.0, 1.5, 0.6543] is singular "
        "(J's smallest singular value 0 m/rad): move it off the singularity"
    )


def test_q_d_meets_the_fingertip_path_and_the_constraints(panda):
    """p(q_d) = x_d to the IK's 1e-12 m and A (q_d - q_s) = 0 to 1e-12 rad, over a circle."""
    d = _desired(panda)
    for t in np.linspace(0.0, 1.0, 21):
        s = d(float(t))
        np.testing.assert_allclose(panda.tip_position(s.q_d), s.x_d, atol=1e-12)
        np.testing.assert_allclose(d.posture.A @ (s.q_d - Q_S), 0.0, atol=1e-12)


def test_rates_are_the_finite_differences_of_q_d(panda):
    """qdot_d and qddot_d against central differences of q_d and qdot_d (h = 1e-4 s): the
    truncation is h^2/6 q''' ~ 1e-8 rad/s (measured below 3e-9 and 2e-7 rad/s^2); tolerances
    2e-8 rad/s and 2e-6 rad/s^2. J qdot_d = xdot_d exactly (to rounding)."""
    d = _desired(panda)
    for t in (0.13, 0.41, 0.77):
        minus, mid, plus = d(t - H_S), d(t), d(t + H_S)
        np.testing.assert_allclose(mid.qdot_d, (plus.q_d - minus.q_d) / (2 * H_S), atol=2e-8)
        np.testing.assert_allclose(mid.qddot_d, (plus.qdot_d - minus.qdot_d) / (2 * H_S), atol=2e-6)
        np.testing.assert_allclose(panda.tip_jacobian(mid.q_d)[1] @ mid.qdot_d, mid.xdot_d, atol=1e-12)
        np.testing.assert_allclose(d.posture.A @ mid.qdot_d, 0.0, atol=1e-12)


def test_the_pose_comes_back_after_a_lap(panda):
    """A pure function of x_d: after one circle the arm is where it started (to 1e-12 rad),
    with no drift in the null space."""
    d = _desired(panda)
    start = d(0.0).q_d
    for t in np.linspace(0.0, 1.0, 101)[1:]:
        end = d(float(t)).q_d
    np.testing.assert_allclose(end, start, atol=1e-12)


def test_the_table_equals_the_per_call_solution(panda):
    """tabulate (batched Newton) against solve (one time at a time): 1e-12 rad."""
    d = _desired(panda)
    t = np.arange(0, 600) * 1e-3
    rows = [d.to_base(*d.task_path(float(ti))) for ti in t]
    x, xd, xdd = (np.array([r[i] for r in rows]) for i in range(3))
    q, qdot, qddot = d.tabulate(t, x, xd, xdd)
    fresh = _desired(panda)
    for i in (0, 17, 333, 599):
        s = fresh(float(t[i]))
        np.testing.assert_allclose(q[i], s.q_d, atol=1e-12)
        np.testing.assert_allclose(qdot[i], s.qdot_d, atol=1e-10)
        np.testing.assert_allclose(qddot[i], s.qddot_d, atol=1e-8)


def test_solve_ik_from_a_far_seed_lands_on_the_constraint_set(panda):
    c = PostureConstraint(panda, Q_S)
    target = panda.tip_position(Q_S) + np.array([0.05, 0.04, -0.03])
    q, _ = solve_ik(panda, target, Q_S + 0.3, c)
    np.testing.assert_allclose(panda.tip_position(q), target, atol=1e-12)
    np.testing.assert_allclose(c.A @ (q - Q_S), 0.0, atol=1e-12)


def test_solve_ik_without_a_posture_holds_the_seeds_own(panda):
    """The default posture is q_start's: the null-space part of the seed is kept."""
    target = panda.tip_position(Q_S) + np.array([0.02, -0.01, 0.03])
    q, _ = solve_ik(panda, target, Q_S)
    np.testing.assert_allclose(panda.tip_position(q), target, atol=1e-12)
    np.testing.assert_allclose(PostureConstraint(panda, Q_S).A @ (q - Q_S), 0.0, atol=1e-12)


def test_a_path_into_a_joint_limit_is_refused_with_the_joint_and_time(panda):
    """A fingertip pulled back towards the base at 0.5 m/s leans the shoulder (joint 2)
    back to its limit -1.7628 rad: measured, within the 0.05 rad margin at t = 0.875 s."""
    p0, v = panda.tip_position(Q_S), np.array([-0.5, 0.0, 0.0])

    def inward(t):
        return p0 + v * t, v, np.zeros(3)

    d = JointDesired(panda, inward, np.eye(3), np.zeros(3), Q_S)
    t = np.arange(0, 1400) * 1e-3
    x = p0 + t[:, None] * v
    with pytest.raises(JointLimitError, match=r"joint 2 of 'panda' .* t = 0.875 s.*ik_seed_rad") as e:
        d.tabulate(t, x, np.tile(v, (len(t), 1)), np.zeros_like(x))
    assert e.value.joint == 1 and e.value.q_rad < -1.7628 + 0.05
    assert str(e.value).endswith(
        "rad of its limits [-1.7628, 1.7628]: move the robot's base or the path, or choose another "
        "ik_seed_rad (posture)"
    ), str(e.value)


@pytest.mark.parametrize("scenario_name", ["panda", "panda_a465"])
def test_the_bundled_panda_paths_keep_off_the_limits_and_the_algorithmic_singularities(scenario_name):
    """Along the whole desired path of each Panda (every 0.1 s of the grid): q_d stays at least
    0.8 rad inside every joint limit (measured 0.823 rad in panda, 0.832 rad in panda_a465, on
    joint 4), and the extended Jacobian's smallest singular value stays above 0.25 (measured
    0.283): no algorithmic singularity on the way."""
    from agents.controller import ControllerObserver
    from coop.scenario import load_scenario
    from coop.scenarios import bundled

    sc = load_scenario(bundled(scenario_name))
    for robot in (r for r in sc.robot_names if sc.robot(r).model == "panda"):
        c = ControllerObserver(sc, robot)
        q_d, m = c.time_parts.q_d, c.model
        assert np.minimum(q_d - m.q_lower, m.q_upper - q_d).min() > 0.8
        smallest = min(
            np.linalg.svd(c.desired.posture.jacobian(m.tip_jacobian(q)[1]), compute_uv=False)[-1]
            for q in q_d[::100]
        )
        assert smallest > 0.25


def test_a_task_rate_is_extended_by_zeros_for_one_row_or_many():
    panda = RobotModel("panda")  # 7 joints: r = 4 extra rows
    posture = PostureConstraint(panda, np.zeros(panda.n))
    v = np.array([0.1, -0.2, 0.3])
    np.testing.assert_array_equal(posture.task_rhs(v), [0.1, -0.2, 0.3, 0, 0, 0, 0])
    rows = posture.task_rhs(np.stack([v, 2 * v]))
    assert rows.shape == (2, 7)
    np.testing.assert_array_equal(rows[1], [0.2, -0.4, 0.6, 0, 0, 0, 0])


def test_an_arm_of_fewer_than_three_joints_is_one_sentence():
    with pytest.raises(PostureError) as info:
        PostureConstraint(RobotModel("a465"), np.zeros(2))
    assert str(info.value) == "an arm of 2 joints cannot place its fingertip in 3-D: use n >= 3"
