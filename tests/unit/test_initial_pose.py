"""Where the plant places an arm before the run (agents.controller.initial_joint_positions):
q_d(0), the joints that put the fingertip-sphere centre on the task path's start x_d(0).

Closed form checked: forward kinematics (Pinocchio) of q0, base to world, against
coop.scenario.task_path.TaskPath at t = 0, to 1e-9 m. On short the approach starts at 0.2 s,
so x_d(1 s) lies centimetres away: a q0 taken at any other time fails.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.controller import initial_joint_positions
from agents.robot_model import RobotModel
from coop import models
from coop.scenario import load_scenario
from coop.scenario.task_path import TaskPath
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))


@pytest.mark.parametrize("robot", SHORT.robot_names)
def test_the_initial_pose_puts_the_fingertip_on_the_path_at_t_0(robot):
    spec = SHORT.robot(robot)
    q0 = initial_joint_positions(SHORT, robot)
    tip_world_m = spec.R_world_base @ RobotModel(spec.model).tip_position(q0) + np.asarray(
        spec.base_pos_in_world_m
    )
    path = TaskPath(SHORT, robot, models.fingertip_radius_m(spec.model))
    np.testing.assert_allclose(tip_world_m, path(0.0)[0], atol=1e-9)
    assert np.linalg.norm(path(1.0)[0] - path(0.0)[0]) > 0.01  # the approach has moved it by then
