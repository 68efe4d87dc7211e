"""Reference velocities of the controller-observer: equations (5), (7) and (8) of the paper.

Symbols (per finger i, index dropped): q_d, qdot_d, qddot_d desired joint trajectory; q_hat,
qdot_hat the observer's estimates; z = q - q_hat the observation error; Lambda = k I; beta > 0;
p, pdot the constrained position and velocity, p_d their desired values, Delta p = p - p_d.
Units: rad, rad/s, rad/s^2, m, m/s.
"""

from __future__ import annotations

import numpy as np

from agents.constraint import Projection


def qdot_r(o: Projection, qdot_d, q_hat, q_d, Lambda: float, pdot_d, beta: float, delta_p) -> np.ndarray:
    """(5): qdot_r = Q (qdot_d - Lambda (q_hat - q_d)) + J_phi^+ (pdot_d - beta Delta p)."""
    return o.project(qdot_d - Lambda * (q_hat - q_d)) + o.pseudo(pdot_d - beta * delta_p)


def qddot_r_hat(
    o: Projection,
    qddot_d,
    qdot_hat,
    qdot_d,
    q_hat,
    q_d,
    Lambda: float,
    pddot_d,
    pdot,
    pdot_d,
    beta: float,
    delta_p,
) -> np.ndarray:
    """(7): the estimate of qddot_r, which the law uses in place of the unmeasurable one.

        Q (qddot_d - Lambda (qdot_hat - qdot_d)) + J^+ (pddot_d - beta (pdot - pdot_d))
        + dQ/dt (qdot_d - Lambda (q_hat - q_d)) + dJ^+/dt (pdot_d - beta Delta p)

    with dQ/dt and dJ^+/dt evaluated along qdot_o (see :func:`qdot_o`).
    """
    position_part = qdot_d - Lambda * (q_hat - q_d)
    force_part = pdot_d - beta * delta_p
    return (
        o.project(qddot_d - Lambda * (qdot_hat - qdot_d))
        + o.pseudo(pddot_d - beta * (pdot - pdot_d))
        + o.project_rate(position_part)
        + o.pseudo_rate(force_part)
    )


def qdot_o(qdot_hat, Lambda: float, z) -> np.ndarray:
    """(8): qdot_o = qdot_hat - Lambda z [rad/s]."""
    return qdot_hat - Lambda * z


def qdot_r_and_qddot_r_hat(
    o: Projection,
    q_d,
    qdot_d,
    qddot_d,
    q_hat,
    qdot_hat,
    Lambda: float,
    pdot_d,
    pddot_d,
    pdot,
    beta: float,
    delta_p,
) -> tuple[np.ndarray, np.ndarray]:
    """(5) and (7) together, as the controller computes them at every step.

    Both project the same position part a = qdot_d - Lambda (q_hat - q_d) and force part
    f = pdot_d - beta Delta p; (7) adds b = qddot_d - Lambda (qdot_hat - qdot_d) and
    g = pddot_d - beta (pdot - pdot_d):

        qdot_r      = Q a + J^+ f
        qddot_r_hat = Q b + J^+ g + dQ/dt a + dJ^+/dt f

    so they are formed once, and :meth:`Projection.combine` shares the work between the two
    sums (with one contact, two scalars). Equal to :func:`qdot_r` and :func:`qddot_r_hat` up to
    rounding (tests/unit/test_equations.py).
    """
    a = qdot_d - Lambda * (q_hat - q_d)
    b = qddot_d - Lambda * (qdot_hat - qdot_d)
    f = pdot_d - beta * delta_p
    g = pddot_d - beta * (pdot - pdot_d)
    return o.combine(a, f, b, g)
