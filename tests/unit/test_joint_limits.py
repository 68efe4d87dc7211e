"""agents.desired.check_joint_limits: q_d may come up to JOINT_LIMIT_MARGIN_RAD of a joint
limit, not nearer, and the first row and joint that does are named, with its time and value.
Real model (the A465's limits), rows built by the test.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.desired import JOINT_LIMIT_MARGIN_RAD, JointLimitError, check_joint_limits
from agents.robot_model import RobotModel

ROBOT = RobotModel("a465")
LO, HI = ROBOT.q_lower + JOINT_LIMIT_MARGIN_RAD, ROBOT.q_upper - JOINT_LIMIT_MARGIN_RAD
T = np.array([0.0, 0.001, 0.002])


def test_rows_at_the_margin_itself_pass():
    check_joint_limits(ROBOT, T, np.array([LO, HI, 0.5 * (LO + HI)]))


@pytest.mark.parametrize("side", ["lower", "upper"])
def test_a_row_inside_the_margin_is_named_with_its_joint_time_and_value(side):
    q = np.array([0.5 * (LO + HI)] * 3)
    q[1, 2] = LO[2] - 1e-9 if side == "lower" else HI[2] + 1e-9  # row 1, joint 3: just inside
    with pytest.raises(JointLimitError) as info:
        check_joint_limits(ROBOT, T, q)
    assert (info.value.joint, info.value.t_s, info.value.q_rad) == (2, 0.001, float(q[1, 2]))
    assert "joint 3 of" in str(info.value) and "t = 0.001 s" in str(info.value)
