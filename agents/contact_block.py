"""One step's contact block in Python floats: Property 5 with one contact, (5), (7) and the
contact terms of (11), from the tip's Jacobians that Pinocchio returns.

With the face's inward normal n (base frame), J and dJ/dt the tip's 3 x n position Jacobian
and its rate along qdot_o, and one contact (J_phi is one row, :class:`agents.constraint.OneContact`):

    j = J_phi^T = -J^T n,   jd = dJ_phi/dt^T = -dJ/dt^T n,   a_j = j . j
    jp = J_phi^+ = j / a_j,   jpd = d(J_phi^+)/dt = jd / a_j - j (2 jd . j) / a_j^2
    Delta p = phi(p) - phi_d = (offset - n . p) - phi_d,   pdot = j . qdot_o             (2)
    a = qdot_d - Lambda (q_hat - q_d),      f = pdot_d - beta Delta p
    b = qddot_d - Lambda (qdot_hat - qdot_d),   g = pddot_d - beta (pdot - pdot_d)
    qdot_r      = a + jp s1,            s1 = f - j . a                                    (5)
    qddot_r_hat = b + jp s2 + jpd s1,   s2 = g - j . b - jd . a                           (7)
    tau_c = -K_R (qdot_o - qdot_r) - J_phi^T lambda_d                 (11)'s last terms [N m]

Units: rad, rad/s, rad/s^2, m, N. The numpy forms (:class:`agents.constraint.OneContact`,
:func:`agents.reference.qdot_r_and_qddot_r_hat`, :func:`agents.law.control_torque`) are the
reference: this is the same arithmetic on Python floats, which for a handful of joints costs
less than numpy's per-call overhead on arrays of three (benchmarks/bench_contact_block.py:
27.0 against 14.2 µs for n = 3, 26.3 against 20.3 for n = 7). The two agree to 1e-12
(tests/unit/test_contact_block.py); they are not bit-identical, as the sums' order differs.
"""

from __future__ import annotations

import numpy as np

from agents.constraint import FaceConstraint


class ContactBlock:
    """The face's data as floats, once; :meth:`__call__` is one step's block.

    Args:
        face: the contact face (base frame).
        Lambda: Lambda = k I's k [1/s]; beta [1/s]; K_R: the diagonal of K_R [N m s/rad].
    """

    __slots__ = ("n0", "n1", "n2", "offset_m", "Lambda", "beta", "K_R")

    def __init__(self, face: FaceConstraint, Lambda: float, beta: float, K_R: np.ndarray):
        self.n0, self.n1, self.n2 = (float(c) for c in face.normal)
        self.offset_m = float(face.offset_m)
        self.Lambda, self.beta = float(Lambda), float(beta)
        self.K_R = [float(k) for k in K_R]

    def __call__(
        self,
        J: np.ndarray,
        Jdot: np.ndarray,
        p_tip: np.ndarray,
        q_d: np.ndarray,
        qdot_d: np.ndarray,
        qddot_d: np.ndarray,
        q_hat: np.ndarray,
        qdot_hat: np.ndarray,
        qdot_o: np.ndarray,
        pdot_d: float,
        pddot_d: float,
        phi_d: float,
        lambda_d: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(qdot_r, qddot_r_hat, tau_c), each (n,) (module docstring)."""
        n0, n1, n2, L, beta = self.n0, self.n1, self.n2, self.Lambda, self.beta
        Jx, Jy, Jz = J.tolist()
        Dx, Dy, Dz = Jdot.tolist()
        j = [-(n0 * x + n1 * y + n2 * z) for x, y, z in zip(Jx, Jy, Jz)]
        jd = [-(n0 * x + n1 * y + n2 * z) for x, y, z in zip(Dx, Dy, Dz)]
        inv = 1.0 / sum([x * x for x in j])
        c = 2.0 * sum([x * y for x, y in zip(jd, j)]) * inv * inv
        jp = [x * inv for x in j]
        jpd = [x * inv - y * c for x, y in zip(jd, j)]
        px, py, pz = p_tip.tolist()
        delta_p = (self.offset_m - (n0 * px + n1 * py + n2 * pz)) - phi_d
        qo = qdot_o.tolist()
        pdot = sum([x * y for x, y in zip(j, qo)])
        qd = qdot_d.tolist()
        a = [v - L * (h - p) for v, h, p in zip(qd, q_hat.tolist(), q_d.tolist())]
        b = [v - L * (h - w) for v, h, w in zip(qddot_d.tolist(), qdot_hat.tolist(), qd)]
        s1 = (pdot_d - beta * delta_p) - sum([x * y for x, y in zip(j, a)])
        s2 = (
            (pddot_d - beta * (pdot - pdot_d))
            - sum([x * y for x, y in zip(j, b)])
            - sum([x * y for x, y in zip(jd, a)])
        )
        qdot_r = [x + y * s1 for x, y in zip(a, jp)]
        qddot_r = [x + y * s2 + w * s1 for x, y, w in zip(b, jp, jpd)]
        tau_c = [-k * (o - r) - x * lambda_d for k, o, r, x in zip(self.K_R, qo, qdot_r, j)]
        return np.array(qdot_r), np.array(qddot_r), np.array(tau_c)
