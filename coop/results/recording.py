"""The truth of a run, one row per control period, as the arrays of ``DIR/truth.npz``.

Row k is the instant t_k = k T, before step k: the true state, the agents' estimates at that
instant, and the torque they computed from it (applied over [t_k, t_k + T)). Arrays, for each
robot R (N rows; world frame; SI units):

    t                      [s]
    R.q, R.qdot            true joint positions [rad] and velocities [rad/s]      (N, n)
    R.q_measured           what the encoders gave the agent [rad]                 (N, n)
    R.qdot_est             the agent's joint velocity estimate [rad/s]            (N, n)
    R.q_d                  the agent's desired joint positions [rad]              (N, n)
    R.tau                  torques applied by the plant [N m]                     (N, n)
    R.force_world          contact force the fingertip applies on the object [N]  (N, 3)
    R.force_normal         its component along the push direction [N]             (N,)
    R.force_desired        the desired pushing force lambda_d [N]                 (N,)
    R.ft_force             wrist force sensor, sensor frame [N]                   (N, 3)
    R.tip_pos              fingertip centre [m]                                    (N, 3)
    R.tip_pos_desired      desired fingertip centre [m]                            (N, 3)
    object.pos, object.quat  object pose [m], quaternion (w, x, y, z)             (N, 3), (N, 4)
"""

from __future__ import annotations

import numpy as np

from coop import models
from coop.scenario.desired_force import DesiredForce
from coop.scenario.task_path import TaskPath


class Recorder:
    """Preallocated truth arrays, filled one control period at a time."""

    def __init__(self, scenario, n_joints: dict[str, int]):
        N = scenario.n_steps
        T = scenario.control_period_s
        self.scenario = scenario
        self.arrays: dict[str, np.ndarray] = {"t": np.arange(N) * T}
        self.normals = {}
        for spec in scenario.robots:
            R, n = spec.name, n_joints[spec.name]
            for key in ("q", "qdot", "q_measured", "qdot_est", "q_d", "tau"):
                self.arrays[f"{R}.{key}"] = np.zeros((N, n))
            for key in ("force_world", "ft_force", "tip_pos"):
                self.arrays[f"{R}.{key}"] = np.zeros((N, 3))
            self.arrays[f"{R}.force_normal"] = np.zeros(N)
            # The desired values come from the scenario itself, not from what an agent said.
            path = TaskPath(scenario, R, models.fingertip_radius_m(spec.model))
            self.arrays[f"{R}.tip_pos_desired"] = path.sample(self.arrays["t"])[0]
            self.arrays[f"{R}.force_desired"] = DesiredForce(scenario.force_segments).values(self.arrays["t"])
            self.normals[R] = np.asarray(spec.push_direction_in_world, dtype=float)
        self.arrays["object.pos"] = np.zeros((N, 3))
        self.arrays["object.quat"] = np.zeros((N, 4))
        self.rows = 0
        self._cols: dict[str, tuple] = {}

    def record_robot(self, k: int, name: str, truth, q_measured, qdot_est, q_d) -> None:
        """Row k of robot ``name``: the plant's truth and what its agent estimated."""
        self.record_robot_truth(k, name, truth, q_measured)
        self.record_robot_agent(k, name, truth.tau, qdot_est, q_d)

    def _columns(self, name: str) -> tuple:
        cols = self._cols.get(name)
        if cols is None:  # the arrays of one robot, looked up once rather than every row
            a = self.arrays
            cols = self._cols[name] = tuple(
                a[f"{name}.{c}"]
                for c in (
                    "q",
                    "qdot",
                    "force_world",
                    "force_normal",
                    "ft_force",
                    "tip_pos",
                    "q_measured",
                    "tau",
                    "qdot_est",
                    "q_d",
                )
            )
        return cols

    def record_robot_truth(self, k: int, name: str, truth, q_measured) -> None:
        """The part of row k known before the torques: the state, forces and measurement."""
        q, qdot, force, normal, ft, tip, q_meas = self._columns(name)[:7]
        q[k] = truth.q
        qdot[k] = truth.qdot
        force[k] = truth.force_world
        normal[k] = self.normals[name] @ truth.force_world
        ft[k] = truth.ft_force_sensor
        tip[k] = truth.tip_pos
        q_meas[k] = q_measured

    def record_robot_agent(self, k: int, name: str, tau_applied, qdot_est, q_d) -> None:
        """The part of row k that comes with the torques: the torque applied [N m] and the
        agent's qdot_hat [rad/s] and q_d [rad] (None: not known, recorded as NaN)."""
        tau, est, desired = self._columns(name)[7:]
        tau[k] = tau_applied
        est[k] = float("nan") if qdot_est is None else qdot_est
        desired[k] = float("nan") if q_d is None else q_d

    def record_object(self, k: int, pos, quat) -> None:
        self.arrays["object.pos"][k] = pos
        self.arrays["object.quat"][k] = quat
        self.rows = max(self.rows, k + 1)

    def truth(self) -> dict[str, np.ndarray]:
        """The arrays, cut to the rows recorded (a run stopped early keeps what it has)."""
        return {k: v[: self.rows] for k, v in self.arrays.items()}
