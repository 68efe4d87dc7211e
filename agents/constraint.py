"""The contact constraint (2) of one finger and the joint-space orthogonalization (Property 5).

The finger pushes on a flat face of the object. With the fingertip centre p(q) (base frame), the
face's unit normal n pointing into the object, a point c on the face and the fingertip radius
r, the constraint is the signed gap between the fingertip sphere and the face:

    phi(q) = n . c - r - n . p(q)          [m]     (2): phi = 0 in contact

so that the constraint force term J_phi^T lambda of (1) has lambda >= 0 when the finger pushes
(the face pushes the finger back along -n). With J = dp/dq:

    J_phi = -n^T J                                          [m/rad],  1 x n
    J_phi^+ = J_phi^T (J_phi J_phi^T)^-1                    Penrose pseudo-inverse, n x m
    Q = I - J_phi^+ J_phi                                   projector, rank n - m

and Q J_phi^+ = 0. The time derivatives used in (7) are those of J_phi^+ and Q along a joint
velocity v (the paper's dot-hat Q(qdot_o)), from dJ_phi/dt = -n^T dJ/dt:

    d(J^+)/dt = Jd^T A^-1 - J^T A^-1 (Jd J^T + J Jd^T) A^-1,   A = J J^T
    dQ/dt     = -(d(J^+)/dt J + J^+ Jd)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FaceConstraint:
    """A flat contact face in the robot's base frame.

    Attributes:
        normal: unit normal n of the face, pointing into the object (base frame).
        offset_m: n . c - r [m], so that phi(q) = offset_m - n . p(q).
    """

    normal: np.ndarray
    offset_m: float

    def phi(self, tip_pos: np.ndarray) -> float:
        """Constrained position p = phi(q) [m] from the fingertip centre (base frame)."""
        return float(self.offset_m - self.normal @ tip_pos)

    def jacobian(self, J: np.ndarray) -> np.ndarray:
        """J_phi = -n^T J [m/rad], shape (1, n), from the tip's position Jacobian J (3 x n)."""
        return -(self.normal @ J)[None, :]


@dataclass(frozen=True)
class Orthogonalization:
    """J_phi^+, Q and their time derivatives at one instant (Property 5)."""

    J_phi: np.ndarray
    J_plus: np.ndarray
    Q: np.ndarray
    J_plus_dot: np.ndarray
    Q_dot: np.ndarray


def pseudo_inverse(J_phi: np.ndarray) -> np.ndarray:
    """J_phi^+ = J_phi^T (J_phi J_phi^T)^-1, shape (n, m); J_phi has full row rank m."""
    return J_phi.T @ np.linalg.inv(J_phi @ J_phi.T)


def orthogonalize(J_phi: np.ndarray, J_phi_dot: np.ndarray) -> Orthogonalization:
    """J_phi^+, Q = I - J_phi^+ J_phi, and their derivatives along the velocity of J_phi_dot."""
    if J_phi.shape[0] == 1:
        return _orthogonalize_one(J_phi, J_phi_dot)
    n = J_phi.shape[1]
    A = J_phi @ J_phi.T
    # One contact (m = 1) is the common case: a scalar reciprocal beats a general inverse.
    A_inv = 1.0 / A if A.shape == (1, 1) else np.linalg.inv(A)
    J_plus = J_phi.T @ A_inv
    Q = np.eye(n) - J_plus @ J_phi
    A_dot = J_phi_dot @ J_phi.T + J_phi @ J_phi_dot.T
    J_plus_dot = J_phi_dot.T @ A_inv - J_phi.T @ A_inv @ A_dot @ A_inv
    Q_dot = -(J_plus_dot @ J_phi + J_plus @ J_phi_dot)
    return Orthogonalization(J_phi, J_plus, Q, J_plus_dot, Q_dot)


_EYE: dict[int, np.ndarray] = {}


def _orthogonalize_one(J_phi: np.ndarray, J_phi_dot: np.ndarray) -> Orthogonalization:
    """One contact (m = 1), the common case, with j = J_phi^T and a = j . j (a scalar):

        J^+ = j / a,   Q = I - j j^T / a,   d(J^+)/dt = jd / a - j (2 jd . j) / a^2,
        dQ/dt = -(d(J^+)/dt j^T + J^+ jd^T)

    the formulas of :func:`orthogonalize` with A = a, written on vectors: a third of the
    time of the general path, per step of every agent.
    """
    j, jd = J_phi[0], J_phi_dot[0]
    n = j.shape[0]
    eye = _EYE.get(n)
    if eye is None:
        eye = _EYE[n] = np.eye(n)
    inv = 1.0 / (j @ j)
    jp = j * inv
    jpd = jd * inv - j * (2.0 * (jd @ j) * inv * inv)
    Q = eye - np.outer(jp, j)
    Q_dot = -(np.outer(jpd, j) + np.outer(jp, jd))
    return Orthogonalization(J_phi, jp[:, None], Q, jpd[:, None], Q_dot)


def free_motion(n: int, m: int = 1) -> Orthogonalization:
    """Free motion, as in the paper before contact: Q = I and J_phi = 0 (so J_phi^+ = 0)."""
    zeros_mn = np.zeros((m, n))
    return Orthogonalization(zeros_mn, zeros_mn.T.copy(), np.eye(n), zeros_mn.T.copy(),
                             np.zeros((n, n)))
