"""Quintic Hermite segment: the C2 blend between two (position, velocity, acceleration) states.

With T = t1 - t0 and the normalised time tau = (t - t0) / T in [0, 1],

    p(t) = c0 + c1 tau + c2 tau^2 + c3 tau^3 + c4 tau^4 + c5 tau^5,   h = p1 - p0,

    c0 = p0,   c1 = v0 T,   c2 = a0 T^2 / 2,
    c3 =  10 h - (6 v0 + 4 v1) T - (3 a0 -   a1) T^2 / 2,
    c4 = -15 h + (8 v0 + 7 v1) T + (3 a0 - 2 a1) T^2 / 2,
    c5 =   6 h - 3 (v0 + v1) T   - (  a0 -   a1) T^2 / 2,

    pdot = sum k c_k tau^(k-1) / T,   pddot = sum k (k-1) c_k tau^(k-2) / T^2,

is the unique quintic with p, pdot, pddot equal to (p0, v0, a0) at t0 and (p1, v1, a1) at
t1. Rest to rest (v = a = 0 at both ends) it is p0 + h (10 tau^3 - 15 tau^4 + 6 tau^5).

Units follow the inputs: positions [m] (or [rad]), velocities per second, accelerations
per second squared; times [s]. Vectors of any dimension d; the frame is the caller's.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def quintic_coefficients(
    duration_s: float,
    p0: ArrayLike,
    v0: ArrayLike,
    a0: ArrayLike,
    p1: ArrayLike,
    v1: ArrayLike,
    a1: ArrayLike,
) -> np.ndarray:
    """The (6, d) coefficients c0..c5 in the normalised time tau (module docstring)."""
    T = float(duration_s)
    p0, v0, a0, p1, v1, a1 = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (p0, v0, a0, p1, v1, a1))
    h, V0, V1, A0, A1 = p1 - p0, v0 * T, v1 * T, a0 * T * T / 2.0, a1 * T * T / 2.0
    return np.stack(
        [
            p0,
            V0,
            A0,
            10.0 * h - 6.0 * V0 - 4.0 * V1 - 3.0 * A0 + A1,
            -15.0 * h + 8.0 * V0 + 7.0 * V1 + 3.0 * A0 - 2.0 * A1,
            6.0 * h - 3.0 * V0 - 3.0 * V1 - A0 + A1,
        ]
    )


class QuinticSegment:
    """p(t), pdot(t), pddot(t) of the quintic from (p0, v0, a0) at t0_s to (p1, v1, a1) at t1_s.

    Outside [t0_s, t1_s] the time is clamped, so the segment returns its end states: the
    owner of a piecewise path picks the segment, this just never extrapolates a quintic.
    """

    def __init__(
        self,
        t0_s: float,
        t1_s: float,
        p0: ArrayLike,
        v0: ArrayLike,
        a0: ArrayLike,
        p1: ArrayLike,
        v1: ArrayLike,
        a1: ArrayLike,
    ):
        if not t1_s > t0_s:
            raise ValueError(f"a quintic segment needs t1_s > t0_s, got [{t0_s}, {t1_s}]")
        self.t0_s, self.t1_s = float(t0_s), float(t1_s)
        self.duration_s = self.t1_s - self.t0_s
        self.coefficients = quintic_coefficients(self.duration_s, p0, v0, a0, p1, v1, a1)

    @classmethod
    def rest_to_rest(cls, t0_s: float, t1_s: float, p0: ArrayLike, p1: ArrayLike) -> QuinticSegment:
        """Zero velocity and acceleration at both ends."""
        z = np.zeros_like(np.atleast_1d(np.asarray(p0, dtype=float)))
        return cls(t0_s, t1_s, p0, z, z, p1, z, z)

    def sample(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration at the times t (shape (N,)) -> three (N, d) arrays."""
        T = self.duration_s
        tau = np.clip((np.atleast_1d(np.asarray(t, dtype=float)) - self.t0_s) / T, 0.0, 1.0)[:, None]
        c0, c1, c2, c3, c4, c5 = self.coefficients
        # Horner's scheme: fewer operations and less rounding than summing powers
        p = c0 + tau * (c1 + tau * (c2 + tau * (c3 + tau * (c4 + tau * c5))))
        v = (c1 + tau * (2.0 * c2 + tau * (3.0 * c3 + tau * (4.0 * c4 + tau * 5.0 * c5)))) / T
        a = (2.0 * c2 + tau * (6.0 * c3 + tau * (12.0 * c4 + tau * 20.0 * c5))) / (T * T)
        return p, v, a

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration at the time t [s], each of shape (d,)."""
        # Same arithmetic as sample(), on (d,) rows: this is on every control step's path.
        T = self.duration_s
        tau = min(max((float(t) - self.t0_s) / T, 0.0), 1.0)
        c0, c1, c2, c3, c4, c5 = self.coefficients
        p = c0 + tau * (c1 + tau * (c2 + tau * (c3 + tau * (c4 + tau * c5))))
        v = (c1 + tau * (2.0 * c2 + tau * (3.0 * c3 + tau * (4.0 * c4 + tau * 5.0 * c5)))) / T
        a = (2.0 * c2 + tau * (6.0 * c3 + tau * (12.0 * c4 + tau * 20.0 * c5))) / (T * T)
        return p, v, a


def quintic_hermite(
    t: float,
    t0_s: float,
    p0: ArrayLike,
    v0: ArrayLike,
    a0: ArrayLike,
    t1_s: float,
    p1: ArrayLike,
    v1: ArrayLike,
    a1: ArrayLike,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One-shot form of QuinticSegment(t0_s, t1_s, p0, v0, a0, p1, v1, a1)(t)."""
    return QuinticSegment(t0_s, t1_s, p0, v0, a0, p1, v1, a1)(t)
