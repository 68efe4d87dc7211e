"""What almost every controller needs of the scenario, for one robot: :class:`RobotContext`.

Frames: "world" is the scenario's world frame (the paper's palm frame: origin at the base of
the A465, x towards the other arm, z up); "base" is the robot's base frame, the frame of its
MJCF model and of Pinocchio (v_world = R_world_base v_base, p_world = base_pos + R p_base).
The fingertip point is the centre of the fingertip sphere. Units: m, s, rad, N, N m.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from agents.controller import contact_face, initial_joint_positions
from agents.desired import JointDesired
from agents.robot_model import RobotModel
from agents.timeline import Timeline
from coop import models
from coop.scenario.desired_force import DesiredForce
from coop.scenario.tangential_force import TangentialForce
from coop.scenario.task_path import TaskPath

if TYPE_CHECKING:
    from agents.constraint import FaceConstraint
    from coop.scenario import Scenario


def initial_pose(scenario: Scenario, robot: str) -> np.ndarray:
    """q0 [rad]: where the plant places the arm before the run, at rest on its desired path at
    t = 0 (q_d(0) by inverse kinematics of x_d(0)); the same for every controller."""
    return initial_joint_positions(scenario, robot)


class RobotContext:
    """Robot ``robot`` of ``scenario``: its model, its desired path and force, its contact face.

    Every function of time is tabulated at construction on the control grid t_k = k T (the
    inverse kinematics of the whole run: about as long as the paper's agent takes to start),
    and computed at other times.

    Attributes:
        name: the robot's name; spec: its :class:`coop.scenario.spec.RobotSpec`.
        model: :class:`agents.robot_model.RobotModel` (Pinocchio) with the scenario's
            ``model_error`` applied: what the agent believes, not the plant's true arm.
        n: joint count n_i.
        period_s: control period T [s]; n_steps: control periods in the run.
        q0_rad: the initial pose (:func:`initial_pose`), (n,) [rad].
        R_world_base: (3, 3) rotation base -> world; base_pos_in_world_m: (3,) [m].
        push_direction_world, push_direction_base: unit normal n of the contact face,
            pointing into the object, (3,), world and base frame.
        face: the contact face in the base frame (:class:`agents.constraint.FaceConstraint`:
            ``face.phi(p_base)`` [m] is the gap between the fingertip sphere and the face's
            plane, 0 in contact).
        fingertip_radius_m: radius of the fingertip sphere [m].
    """

    def __init__(self, scenario: Scenario, robot: str):
        spec = scenario.robot(robot)
        self.scenario, self.name, self.spec = scenario, robot, spec
        err = spec.model_error
        self.model = RobotModel(spec.model, err.mass_scale, err.damping_scale)
        self.n = self.model.n
        self.period_s = float(scenario.control_period_s)
        self.n_steps = scenario.n_steps
        self.fingertip_radius_m = models.fingertip_radius_m(spec.model)
        self.R_world_base = spec.R_world_base
        self.base_pos_in_world_m = np.asarray(spec.base_pos_in_world_m, dtype=float)
        self.push_direction_world = np.asarray(spec.push_direction_in_world, dtype=float)
        self.push_direction_base = self.R_world_base.T @ self.push_direction_world
        self.face: FaceConstraint = contact_face(scenario, spec)
        self.task_path = TaskPath(scenario, robot, self.fingertip_radius_m)
        self._joints = JointDesired(
            self.model, self.task_path, spec.R_world_base, spec.base_pos_in_world_m, spec.ik_seed_rad
        )
        self._force = DesiredForce(scenario.force_segments)
        self._tangential = TangentialForce(scenario, robot, self.task_path)
        self.q0_rad = initial_pose(scenario, robot)
        self._zero = np.zeros(self.n)
        # Every grid time t_k = k T tabulated once, as the paper's agent does (agents.time_part):
        # a step at t_k reads rows; any other time is computed when asked.
        tl = self._timeline = Timeline(
            scenario, self.task_path, self._force, self._joints.R_base_world, self._joints.base_pos
        )
        t = np.arange(tl.n_steps + 1) * tl.T
        self._world = self.task_path.sample(t)
        self._q = self._joints.tabulate(t, tl.x_d, tl.xdot_d, tl.xddot_d)
        for a in (*self._world, *self._q, tl.x_d, tl.xdot_d, tl.xddot_d):
            a.flags.writeable = False  # rows are handed out: nobody may change the table

    # --- the desired motion and force, functions of time t [s] ---------------------------------
    def desired_tip_world(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x_d, xdot_d, xddot_d) of the fingertip centre at t [s], world frame [m, m/s, m/s^2]."""
        k = self._timeline.index(t_s)
        return self.task_path(t_s) if k is None else (self._world[0][k], self._world[1][k], self._world[2][k])

    def desired_tip_base(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x_d, xdot_d, xddot_d) at t [s], base frame [m, m/s, m/s^2]."""
        return self._timeline.path(t_s)

    def desired_joints(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_d, qdot_d, qddot_d) at t [s] [rad, rad/s, rad/s^2]: the inverse kinematics of
        x_d(t) (:mod:`agents.desired`), read off the table at a grid time k T, else solved
        (Newton's method warm-started at the last call)."""
        k = self._timeline.index(t_s)
        if k is not None:
            return self._q[0][k], self._q[1][k], self._q[2][k]
        d = self._joints(t_s)
        return d.q_d, d.qdot_d, d.qddot_d

    def desired_force_N(self, t_s: float) -> float:
        """lambda_d(t) [N]: the desired normal force along the push direction (0 outside the
        scenario's force segments)."""
        return self._timeline.force(t_s)

    def in_contact(self, t_s: float) -> bool:
        """Whether t [s] is in a constrained phase of the scenario (the finger on the object)."""
        return self._timeline.in_contact(t_s)

    def desired_tangential_force_world_N(self, t_s: float) -> np.ndarray:
        """f_td(t) [N], (3,), world frame: the scenario's desired tangential force of this
        finger (force.tangential; zeros for "zero", the paper)."""
        return self._tangential(t_s)

    # --- the model at joint positions q [rad] ---------------------------------------------------
    def gravity_torque_Nm(self, q_rad: np.ndarray) -> np.ndarray:
        """g(q) [N m], (n,): the joint torques that hold the arm still at q against gravity."""
        return self.model.inverse_dynamics(np.asarray(q_rad, dtype=float), self._zero, self._zero)

    def tip_position_base(self, q_rad: np.ndarray) -> np.ndarray:
        """p(q) [m], (3,), base frame."""
        return self.model.tip_position(np.asarray(q_rad, dtype=float))

    def tip_position_world(self, q_rad: np.ndarray) -> np.ndarray:
        """p(q) [m], (3,), world frame."""
        return self.base_pos_in_world_m + self.R_world_base @ self.tip_position_base(q_rad)

    def tip_jacobian_base(self, q_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(p [m], J = dp/dq (3, n) [m/rad]), base frame."""
        return self.model.tip_jacobian(np.asarray(q_rad, dtype=float))

    def tip_jacobian_world(self, q_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(p [m], J = dp/dq (3, n) [m/rad]), world frame."""
        p, J = self.tip_jacobian_base(q_rad)
        return self.base_pos_in_world_m + self.R_world_base @ p, self.R_world_base @ J
