"""The velocity observer (13)-(14) of the paper, discretized at the control period.

    d/dt q_hat      = qdot_o_hat + Lambda z + k_d z                        (13)
    d/dt qdot_o_hat = qddot_r_hat + k_d Lambda z                           (14)

with z = q - q_hat. The observer's estimate of the joint velocity is the right side of (13),
qdot_hat = qdot_o_hat + (Lambda + k_d) z, and (8) gives qdot_o = qdot_hat - Lambda z. It needs
no model of the robot: only the measured q and the law's qddot_r_hat.

Discretization: forward (explicit) Euler at the control period T. Why: the estimate at step k
must use q_k and nothing later (the torque of step k depends on it), and the observer's own
poles, at -Lambda and -k_d (21 and 12 rad/s for the paper's gains), satisfy |pole| T <= 0.02 at
T = 1 ms, far inside Euler's stability region (|1 + pole T| < 1 for |pole| T < 2).

Missed measurements (a real-time agent that skips to the newest state, e.g. after its host
stalled it): the update after each step is one period, and before the next measurement, p
periods later, the state is carried over the p - 1 periods without one along the desired
path's change over them (:meth:`Observer.skip`). One Euler step over the whole gap instead
would leave |pole| p T > 2 for gaps over about 95 ms, outside the stability region, and a
state p - 1 periods stale turns the motion over the gap into z, and z into a velocity error
of (Lambda + k_d) z. The desired path is what the arm followed meanwhile: the plant applies
the agent's horizon, the feedforward along it (:mod:`agents.feedforward`).
"""

from __future__ import annotations

import numpy as np


class Observer:
    """State (q_hat, qdot_o_hat) of (13)-(14) for one finger.

    Attributes:
        q_hat: joint position estimate [rad].
        qdot_o_hat: the observer's second state [rad/s].
    """

    def __init__(self, q0: np.ndarray, Lambda: float, k_d: float, period_s: float):
        self.Lambda = float(Lambda)
        self.k_d = float(k_d)
        self.period_s = float(period_s)
        self.q_hat = np.array(q0, dtype=float)
        self.qdot_o_hat = np.zeros_like(self.q_hat)  # the arm starts at rest
        self._L_plus_kd = self.Lambda + self.k_d  # the gains' products, once: same floats
        self._kd_L = self.k_d * self.Lambda

    def outputs(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Observation error z = q - q_hat [rad] and velocity estimate qdot_hat (13) [rad/s]."""
        z = q - self.q_hat
        return z, self.qdot_o_hat + self._L_plus_kd * z

    def update(self, z: np.ndarray, qdot_hat: np.ndarray, qddot_r_hat: np.ndarray, periods: int = 1) -> None:
        """One forward-Euler step of (13)-(14) over ``periods`` control periods.

        More than one period when the measurements of the steps between were never
        processed (a real-time agent that skips to the newest state).
        """
        T = self.period_s * periods
        # New arrays, never in place: an Estimate handed out before holds the old q_hat.
        self.q_hat = self.q_hat + T * qdot_hat
        self.qdot_o_hat = self.qdot_o_hat + T * (qddot_r_hat + self._kd_L * z)

    def skip(self, dq_d: np.ndarray, dqdot_d: np.ndarray) -> None:
        """Periods without a measurement: q_hat and qdot_o_hat move by the desired path's
        change over them, dq_d [rad] and dqdot_d [rad/s] (module docstring)."""
        self.q_hat = self.q_hat + dq_d
        self.qdot_o_hat = self.qdot_o_hat + dqdot_d
