"""The control law (11) of the paper.

    tau = H(q) qddot_r_hat + C(q, qdot_r) qdot_r + D qdot_r + g(q)
          - K_R (qdot_o - qdot_r) - J_phi^T(q) lambda_d                    [N m]

One RNEA call at (q, qdot_r, qddot_r_hat) gives H qddot_r_hat + C(q, qdot_r) qdot_r + g, since
RNEA(q, v, a) = H(q) a + C(q, v) v + g(q). The force enters only as the feedforward of the
desired force lambda_d: no force is measured.
"""

from __future__ import annotations

import numpy as np

from agents.robot_model import RobotModel


def control_torque(model: RobotModel, q, qdot_r, qddot_r_hat, qdot_o, K_R: np.ndarray,
                   J_phi: np.ndarray, lambda_d: np.ndarray) -> np.ndarray:
    """(11): joint torques [N m]. K_R is the diagonal of K_R [N m s/rad]; lambda_d [N]."""
    return (model.inverse_dynamics(q, qdot_r, qddot_r_hat)
            - K_R * (qdot_o - qdot_r)
            - J_phi.T @ lambda_d)
