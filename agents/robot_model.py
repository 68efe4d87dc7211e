"""One arm's rigid-body model, read by Pinocchio from the same MJCF file the plant simulates.

Frames: everything here is in the robot's **base frame** (the MJCF file's world); the agent
converts world-frame data of the scenario into it once, at start-up. The fingertip point is the
centre of the fingertip sphere (site ``tip``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coop import models

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class RobotModel:
    """Dynamics (1) and fingertip kinematics of one arm.

    A model error (what an agent believes, never the plant: see scenario.ModelError) is applied
    here: every body's spatial inertia (mass m_j and rotational inertia I_j about its centre of
    mass c_j) becomes mass_scale (m_j, I_j) with c_j unchanged, so H(q), C(q, v) and g(q) all
    scale by mass_scale; the rotor armature (a motor property, inside H) is left as it is. The
    viscous friction becomes D_i = damping_scale D_i,true. Both 1.0: the plant's own model.

    Attributes:
        n: number of joints n_i.
        damping: viscous joint friction, the diagonal of D_i [N m s/rad].
        mass_scale, damping_scale: the model error applied [-].
        q_lower, q_upper: joint limits [rad].
    """

    def __init__(self, model_name: str, mass_scale: float = 1.0, damping_scale: float = 1.0):
        self.model = pin.buildModelFromMJCF(str(models.model_path(model_name)))
        self.mass_scale, self.damping_scale = float(mass_scale), float(damping_scale)
        if self.mass_scale != 1.0:
            for j, inertia in enumerate(self.model.inertias):
                self.model.inertias[j] = pin.Inertia(
                    inertia.mass * self.mass_scale, inertia.lever.copy(), inertia.inertia * self.mass_scale
                )
        self.data = self.model.createData()
        self.tip_frame = self.model.getFrameId(models.TIP_SITE)
        self.n = self.model.nv
        self._zero_v = np.zeros(self.n)
        self.damping = self.model.damping.copy() * self.damping_scale
        self.q_lower = self.model.lowerPositionLimit.copy()
        self.q_upper = self.model.upperPositionLimit.copy()

    def tip_position(self, q: np.ndarray) -> np.ndarray:
        """Fingertip centre in the base frame [m]."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.tip_frame].translation.copy()

    def tip_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fingertip centre [m] and its 3 x n position Jacobian J = dp/dq [m/rad], base frame."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        J = pin.getFrameJacobian(self.model, self.data, self.tip_frame, _LWA)[:3]
        return self.data.oMf[self.tip_frame].translation.copy(), J

    def tip_jacobians(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Fingertip centre p [m], its position Jacobian J [m/rad] and the tool's angular
        Jacobian J_w [rad/rad] (omega = J_w qdot), base frame: :meth:`tip_jacobian_and_rate`'s
        with ``angular`` but without dJ/dt."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        J6 = pin.getFrameJacobian(self.model, self.data, self.tip_frame, _LWA)
        return self.data.oMf[self.tip_frame].translation.copy(), J6[:3], J6[3:]

    def tip_jacobian_and_rate(self, q: np.ndarray, v: np.ndarray, angular: bool = False):
        """Fingertip centre p [m], J [m/rad] and dJ/dt along velocity v [m/(rad s)], base frame;
        with ``angular``, also the tool's angular Jacobian J_w [rad/rad] (omega = J_w qdot).

        dJ/dt = sum_k (dJ/dq_k) v_k: the time variation of the Jacobian when the joints move at
        v. Pinocchio needs computeJointJacobiansTimeVariation first, or it returns zeros.
        """
        m, d = self.model, self.data
        pin.computeJointJacobiansTimeVariation(m, d, q, v)
        pin.updateFramePlacements(m, d)
        J6 = pin.getFrameJacobian(m, d, self.tip_frame, _LWA)
        Jdot = pin.getFrameJacobianTimeVariation(m, d, self.tip_frame, _LWA)[:3]
        p = d.oMf[self.tip_frame].translation.copy()
        return (p, J6[:3], Jdot, J6[3:]) if angular else (p, J6[:3], Jdot)

    def tip_velocity_product(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """dJ/dt(q, v) v [m/s^2], base frame: the fingertip's acceleration when the joints move at
        v with zero joint acceleration, without forming dJ/dt (Pinocchio's classical
        acceleration of the tip after a forward pass with a = 0; equal to
        :meth:`tip_jacobian_and_rate`'s dJ/dt @ v to about 1e-15,
        tests/unit/test_robot_model_kinematics.py)."""
        pin.forwardKinematics(self.model, self.data, q, v, self._zero_v)
        return pin.getFrameClassicalAcceleration(self.model, self.data, self.tip_frame, _LWA).linear

    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """H(q) a + C(q, v) v + D v + g(q) [N m], the left side of (1).

        Pinocchio's RNEA already includes the rotor armature in H; D v is added here.
        """
        return pin.rnea(self.model, self.data, q, v, a) + self.damping * v

    def inertia(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia matrix H(q) [kg m^2], armature included."""
        H = pin.crba(self.model, self.data, q)
        return np.triu(H) + np.triu(H, 1).T
