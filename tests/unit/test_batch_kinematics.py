"""agents/batch_kinematics.py against Pinocchio, one configuration at a time, on both arms.

On 200 random configurations and velocities (seed 3) per arm: the fingertip p to 1e-14 m, the
Jacobian to 1e-13 m/rad and dJ/dt v to 1e-12 m/s^2 (measured: 5.6e-17 m, 1.1e-16 m/rad,
1.8e-15 m/s^2 or less). A wrong axis, placement or term is of order 0.1 or more.
"""

import numpy as np
import pytest

from agents.batch_kinematics import BatchKinematics
from agents.robot_model import RobotModel


@pytest.fixture(scope="module", params=["a465", "a255"])
def arm(request):
    robot = RobotModel(request.param)
    rng = np.random.default_rng(3)
    q = rng.uniform(robot.q_lower, robot.q_upper, size=(200, robot.n))
    v = rng.normal(size=(200, robot.n))
    return robot, BatchKinematics(robot), q, v


def test_tip_and_jacobian_equal_pinocchio(arm):
    robot, batch, q, _ = arm
    p, J = batch.tip_jacobian(q)
    want = [robot.tip_jacobian(qi) for qi in q]
    np.testing.assert_allclose(p, [w[0] for w in want], rtol=0, atol=1e-14)
    np.testing.assert_allclose(J, [w[1] for w in want], rtol=0, atol=1e-13)
    assert np.abs(J).max() > 0.1


def test_velocity_product_equals_pinocchio(arm):
    robot, batch, q, v = arm
    got = batch.tip_velocity_product(q, v)
    want = [robot.tip_velocity_product(qi, vi) for qi, vi in zip(q, v)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert np.abs(got).max() > 0.1
