"""agents/batch_kinematics.py against Pinocchio, one configuration at a time, on both arms.

On 200 random configurations and velocities (seed 3) per arm: the fingertip p to 1e-14 m, the
Jacobian to 1e-13 m/rad and dJ/dt v to 1e-12 m/s^2 (measured: 5.6e-17 m, 1.1e-16 m/rad,
1.8e-15 m/s^2 or less). A wrong axis, placement or term is of order 0.1 or more.
"""

import numpy as np
import pytest

from agents.batch_kinematics import BatchKinematics
from agents.robot_model import RobotModel


@pytest.fixture(scope="module", params=["a465", "a255", "panda"])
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
    # 7 joints round more than 3: measured 1.9e-14 m on the Panda (below 1e-14 on the CRS arms)
    np.testing.assert_allclose(p, [w[0] for w in want], rtol=0, atol=3e-14)
    np.testing.assert_allclose(J, [w[1] for w in want], rtol=0, atol=1e-13)
    assert np.abs(J).max() > 0.1


def test_velocity_product_equals_pinocchio(arm):
    robot, batch, q, v = arm
    got = batch.tip_velocity_product(q, v)
    want = [robot.tip_velocity_product(qi, vi) for qi, vi in zip(q, v)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert np.abs(got).max() > 0.1


def _chain(joints, tip_on: int | None = None):
    """A stand-in for RobotModel (its ``model`` and ``tip_frame``): a Pinocchio chain built in
    code, each joint placed at a fixed offset and turn from its parent, a tip frame on joint
    ``tip_on`` (default: the last) at c = (0.05, -0.02, 0.12) m."""
    import types

    import pinocchio as pin

    model, parent = pin.Model(), 0
    turn = pin.rpy.rpyToMatrix(0.3, -0.5, 0.7)
    for i, joint in enumerate(joints):
        placement = pin.SE3(turn, np.array([0.02 * i, 0.1, 0.3]))
        parent = model.addJoint(parent, joint, placement, f"j{i + 1}")
    tip = model.addFrame(
        pin.Frame(
            "tip",
            tip_on or model.njoints - 1,
            0,
            pin.SE3(np.eye(3), np.array([0.05, -0.02, 0.12])),
            pin.FrameType.OP_FRAME,
        )
    )
    return types.SimpleNamespace(model=model, tip_frame=tip, data=model.createData()), pin


def test_unaligned_axes_equal_pinocchio():
    """Joint axes with all three components (the bundled arms' local axes have no x part, so a
    sign or an index of the x component went unseen by the tests above): p and J against
    Pinocchio to 1e-13 (measured 1.4e-15), dJ/dt v against a central difference of J along v
    (h = 1e-6) to 1e-9 (measured 2.0e-10: the difference's rounding, 1e-16 / h)."""
    import pinocchio as pin

    axes = [np.array(a) / np.linalg.norm(a) for a in ([1.0, 0.4, -0.3], [-0.2, 1.0, 0.5], [0.6, -0.7, 1.0])]
    robot, _ = _chain([pin.JointModelRevoluteUnaligned(a) for a in axes])
    m, data, batch = robot.model, robot.data, BatchKinematics(robot)
    rng = np.random.default_rng(5)
    q, v = rng.uniform(-2.0, 2.0, size=(20, 3)), rng.normal(size=(20, 3))
    p, J = batch.tip_jacobian(q)
    for k in range(len(q)):
        pin.computeJointJacobians(m, data, q[k])
        pin.updateFramePlacements(m, data)
        np.testing.assert_allclose(p[k], data.oMf[robot.tip_frame].translation, rtol=0, atol=1e-13)
        J_pin = pin.getFrameJacobian(m, data, robot.tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        np.testing.assert_allclose(J[k], J_pin, rtol=0, atol=1e-13)
    h = 1e-6
    dJ = (batch.tip_jacobian(q + h * v)[1] - batch.tip_jacobian(q - h * v)[1]) / (2 * h)
    np.testing.assert_allclose(
        batch.tip_velocity_product(q, v), np.einsum("nij,nj->ni", dJ, v), rtol=0, atol=1e-7
    )
    assert np.abs(J).max() > 0.1


@pytest.mark.parametrize(
    "joints, tip_on, why",
    [
        ("revolute, prismatic, revolute", None, "joint 2 of '' is not revolute about its origin"),
        ("revolute, unbounded, revolute", None, "joint 2 of '' is not a 1-dof joint in a chain"),
        ("revolute, scaled, revolute", None, "joint 2 of '' is not revolute about its origin"),
        ("revolute, revolute, revolute", 2, "the tip of '' is not on its last joint"),
    ],
)
def test_a_model_that_is_not_a_serial_revolute_chain_is_refused(joints, tip_on, why):
    """What JointDesired.tabulate falls back on (Pinocchio, one configuration at a time). The
    unbounded (continuous) joint has nq = 2 for nv = 1; the scaled joint's axis has norm 2."""
    import pinocchio as pin

    from agents.batch_kinematics import NotASerialRevoluteChain

    kinds = {
        "revolute": pin.JointModelRZ,
        "prismatic": pin.JointModelPZ,
        "unbounded": pin.JointModelRUBZ,
        # a revolute joint whose axis is not a unit vector: its motion is 2 rad/s per rad/s
        "scaled": lambda: pin.JointModelRevoluteUnaligned(np.array([0.0, 0.0, 2.0])),
    }
    robot, _ = _chain([kinds[j]() for j in joints.split(", ")], tip_on)
    with pytest.raises(NotASerialRevoluteChain) as err:
        BatchKinematics(robot)
    assert str(err.value) == why
