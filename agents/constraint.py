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

from dataclasses import dataclass, field
from typing import Protocol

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
    _outward: np.ndarray = field(init=False, repr=False, compare=False)  # -n, for row()

    def __post_init__(self) -> None:
        object.__setattr__(self, "_outward", -np.asarray(self.normal))

    def phi(self, tip_pos: np.ndarray) -> float:
        """Constrained position p = phi(q) [m] from the fingertip centre (base frame)."""
        return float(self.offset_m - self.normal @ tip_pos)

    def jacobian(self, J: np.ndarray) -> np.ndarray:
        """J_phi = -n^T J [m/rad], shape (1, n), from the tip's position Jacobian J (3 x n)."""
        return -(self.normal @ J)[None, :]

    def row(self, J: np.ndarray) -> np.ndarray:
        """J_phi^T = -J^T n [m/rad], shape (n,): :meth:`jacobian`'s one row, as a vector
        (what :class:`OneContact` holds). The same for dJ/dt gives dJ_phi/dt^T."""
        return self._outward @ J


class Projection(Protocol):
    """What (5) and (7) need of J_phi^+ and Q: their products with vectors (Property 5).

    :class:`Orthogonalization` (any number of contacts), :class:`OneContact` and
    :class:`FreeMotion` implement it.
    """

    @property
    def J_phi(self) -> np.ndarray: ...  # (m, n)

    def project(self, u: np.ndarray) -> np.ndarray: ...  # Q u
    def project_rate(self, u: np.ndarray) -> np.ndarray: ...  # dQ/dt u
    def pseudo(self, w: np.ndarray) -> np.ndarray: ...  # J_phi^+ w
    def pseudo_rate(self, w: np.ndarray) -> np.ndarray: ...  # d(J_phi^+)/dt w

    def combine(
        self, a: np.ndarray, f: np.ndarray, b: np.ndarray, g: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(Q a + J^+ f,  Q b + J^+ g + dQ/dt a + dJ^+/dt f): the sums of (5) and (7).

        a, b: joint space (n,); f, g: constraint space (m,), or floats where m = 1 (and in
        free motion, where they are not used)."""
        ...


def combine(o: Projection, a, f, b, g) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`Projection.combine` from the four products, for any projection."""
    return o.project(a) + o.pseudo(f), o.project(b) + o.pseudo(g) + o.project_rate(a) + o.pseudo_rate(f)


@dataclass(frozen=True)
class Orthogonalization:
    """J_phi^+, Q and their time derivatives at one instant (Property 5).

    The laws use them only applied to vectors, through :meth:`project` (Q u),
    :meth:`project_rate` (dQ/dt u), :meth:`pseudo` (J_phi^+ u) and :meth:`pseudo_rate`
    (d(J_phi^+)/dt u), so that the one-contact case (:class:`OneContact`) can do it on vectors.
    """

    J_phi: np.ndarray
    J_plus: np.ndarray
    Q: np.ndarray
    J_plus_dot: np.ndarray
    Q_dot: np.ndarray

    def project(self, u: np.ndarray) -> np.ndarray:
        """Q u: the part of the joint vector u that leaves the constraint unchanged."""
        return self.Q @ u

    def project_rate(self, u: np.ndarray) -> np.ndarray:
        """dQ/dt u."""
        return self.Q_dot @ u

    def pseudo(self, w: np.ndarray) -> np.ndarray:
        """J_phi^+ w, w in constraint space (m,)."""
        return self.J_plus @ w

    def pseudo_rate(self, w: np.ndarray) -> np.ndarray:
        """d(J_phi^+)/dt w."""
        return self.J_plus_dot @ w

    def combine(self, a, f, b, g):
        return combine(self, a, f, b, g)


class OneContact:
    """:class:`Orthogonalization` for one contact (m = 1), held as vectors: with
    j = J_phi^T, a = j . j and jd = dJ_phi/dt^T,

        J^+ = j / a = jp,   Q u = u - jp (j . u),   d(J^+)/dt = jd / a - j (2 jd . j) / a^2 = jpd,
        dQ/dt u = -(jpd (j . u) + jp (jd . u)),

    the formulas of :func:`orthogonalize` with A = a. Applied to vectors, they spare the n x n
    products of the general path: every agent's step in contact takes this path. The matrices
    (J_phi, J_plus, Q, ...) are built on demand, for tests and diagnostics.

    With one contact the sums of (5) and (7) share their scalars (:meth:`combine`):

        Q a + J^+ f                         = a + jp s1,              s1 = f - j . a
        Q b + J^+ g + dQ/dt a + dJ^+/dt f   = b + jp s2 + jpd s1,     s2 = g - j . b - jd . a

    Args:
        j: J_phi^T [m/rad], shape (n,).
        jd: dJ_phi/dt^T [m/(rad s)], shape (n,).
    """

    __slots__ = ("j", "jd", "jp", "jpd")

    def __init__(self, j: np.ndarray, jd: np.ndarray):
        # Python floats: numpy scalars cost several times more per operation.
        inv = 1.0 / float(j @ j)
        self.j, self.jd = j, jd
        self.jp = j * inv
        self.jpd = jd * inv - j * (2.0 * float(jd @ j) * inv * inv)

    def project(self, u: np.ndarray) -> np.ndarray:
        return u - self.jp * (self.j @ u)

    def project_rate(self, u: np.ndarray) -> np.ndarray:
        return -(self.jpd * (self.j @ u) + self.jp * (self.jd @ u))

    def pseudo(self, w: np.ndarray) -> np.ndarray:
        return self.jp * w[0]

    def pseudo_rate(self, w: np.ndarray) -> np.ndarray:
        return self.jpd * w[0]

    def combine(self, a, f, b, g):
        # f and g: floats (the controller's), or arrays of shape (1,)
        j = self.j
        s1 = f - float(j @ a)
        s2 = g - float(j @ b) - float(self.jd @ a)
        return a + self.jp * s1, b + self.jp * s2 + self.jpd * s1

    @property
    def J_phi(self) -> np.ndarray:
        return self.j[None, :]

    @property
    def J_plus(self) -> np.ndarray:
        return self.jp[:, None]

    @property
    def J_plus_dot(self) -> np.ndarray:
        return self.jpd[:, None]

    @property
    def Q(self) -> np.ndarray:
        return np.eye(self.j.shape[0]) - np.outer(self.jp, self.j)

    @property
    def Q_dot(self) -> np.ndarray:
        return -(np.outer(self.jpd, self.j) + np.outer(self.jp, self.jd))


class FreeMotion:
    """:class:`Orthogonalization` of free motion, as in the paper before contact: Q = I and
    J_phi = 0 (so J_phi^+ = 0 and both rates vanish)."""

    __slots__ = ("J_phi", "_zeros")

    def __init__(self, n: int, m: int):
        self.J_phi = np.zeros((m, n))
        self._zeros = np.zeros(n)

    def project(self, u: np.ndarray) -> np.ndarray:
        return u

    def project_rate(self, u: np.ndarray) -> np.ndarray:
        return self._zeros

    def pseudo(self, w: np.ndarray) -> np.ndarray:
        return self._zeros

    def pseudo_rate(self, w: np.ndarray) -> np.ndarray:
        return self._zeros

    def combine(self, a, f, b, g):
        return a, b

    @property
    def J_plus(self) -> np.ndarray:
        return self.J_phi.T.copy()

    @property
    def J_plus_dot(self) -> np.ndarray:
        return self.J_phi.T.copy()

    @property
    def Q(self) -> np.ndarray:
        return np.eye(self.J_phi.shape[1])

    @property
    def Q_dot(self) -> np.ndarray:
        n = self.J_phi.shape[1]
        return np.zeros((n, n))


def pseudo_inverse(J_phi: np.ndarray) -> np.ndarray:
    """J_phi^+ = J_phi^T (J_phi J_phi^T)^-1, shape (n, m); J_phi has full row rank m."""
    return J_phi.T @ np.linalg.inv(J_phi @ J_phi.T)


def orthogonalize(J_phi: np.ndarray, J_phi_dot: np.ndarray) -> Projection:
    """J_phi^+, Q = I - J_phi^+ J_phi, and their derivatives along the velocity of J_phi_dot."""
    if J_phi.shape[0] == 1:
        return OneContact(J_phi[0], J_phi_dot[0])
    n = J_phi.shape[1]
    A = J_phi @ J_phi.T
    A_inv = np.linalg.inv(A)
    J_plus = J_phi.T @ A_inv
    Q = np.eye(n) - J_plus @ J_phi
    A_dot = J_phi_dot @ J_phi.T + J_phi @ J_phi_dot.T
    J_plus_dot = J_phi_dot.T @ A_inv - J_phi.T @ A_inv @ A_dot @ A_inv
    Q_dot = -(J_plus_dot @ J_phi + J_plus @ J_phi_dot)
    return Orthogonalization(J_phi, J_plus, Q, J_plus_dot, Q_dot)  # type: ignore[return-value]


def free_motion(n: int, m: int = 1) -> FreeMotion:
    """Free motion, as in the paper before contact: Q = I and J_phi = 0 (so J_phi^+ = 0)."""
    return FreeMotion(n, m)
