"""The built-in ``force_feedback``: the ``impedance`` baseline plus an explicit force loop on the
normal force measured by the robot's wrist force sensor. What a force sensor buys.

It needs the sensor: the robot's ``robots[i].force_sensor = true`` (a run without it is refused
at start-up, :func:`agents.controller_loader.check_sensors`). Each period the plant sends this
robot, and it alone, its wrist reading f_w [N], world frame: the force the fingertip applies on
the object, compensated for the tool's weight (:class:`bus_schema.StateMsg`'s
``wrist_force_N``). The law is :mod:`agents.impedance`'s with the desired normal force
corrected by a PI loop on the measured one:

    lambda_m   = n_w . f_w                     measured normal force (n_w: the push
                                               direction, world frame)                 [N]
    e_lambda   = lambda_d(t) - lambda_m        normal force error                      [N]
    I         <- clamp(I + e_lambda T_k, +-I_max / k_i)    its integral, k_i I within
                                               +-I_max (anti-windup; T_k = periods T)  [N s]
    Delta      = k_p e_lambda + k_i I          the loop's correction                   [N]
    tau        = the impedance law with f_d = n (lambda_d + Delta) + f_td              [N m]

in the constrained phases only (the paper's contact phases; free motion has no force to
measure and I is reset to 0 there). Base-frame vectors as in :mod:`agents.impedance`; n is
the same push direction in the base frame. The stiffness along n still acts: the loop's
integral takes over from it what the contact's sink and the path's errors leave.

Gains (``robots[i].controller_options``, each optional, with the impedance's): ``force_kp``
(k_p [-]), ``force_ki`` (k_i [1/s]) and ``force_integral_limit_N`` (I_max [N]). The defaults,
k_p = 1, k_i = 100 1/s and I_max = 10 N, on the impedance's defaults, were chosen by
measurement on ``short`` in process (2026-12-24; the worse arm's force RMS error [N], ideal
encoders / a torque delay of 2 periods; README "The baselines"):

- proportional alone: k_p = 0.3: 0.129 / 0.135, k_p = 1: 0.084 / 0.088, k_p = 3: unstable
  (11.1 N; with the delay the box is lost);
- k_p = 1 with k_i = 30: 0.0072 / 0.0142; 100: 0.0026 / 0.0066; 300: 0.0020 / 0.0040; 1000:
  0.0023 / 6.2 (the delay makes it ring). k_i = 100 keeps a factor 10 from that;
- under 200 counts/deg + 1e-4 rad of noise the loop leaves 0.191 N (k_i = 100) and 0.190 N
  (300), the impedance's 0.287 N: the quantised velocity's torque noise is faster than it.
The tracking is the impedance's (0.111-0.114 mm).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from agents.impedance import DEFAULTS as IMPEDANCE_DEFAULTS
from agents.impedance import ImpedanceController

if TYPE_CHECKING:
    from coop.scenario import Scenario

#: The options and their defaults: the impedance's and the force loop's (module docstring).
DEFAULTS: dict[str, Any] = {
    **IMPEDANCE_DEFAULTS,
    "force_kp": 1.0,
    "force_ki": 100.0,
    "force_integral_limit_N": 10.0,
}


class ForceFeedbackController(ImpedanceController):
    """The law of the module docstring for robot ``robot`` of ``scenario``."""

    sensors = ("wrist_force",)
    defaults = DEFAULTS

    def __init__(self, scenario: Scenario, robot: str, options: Mapping[str, Any]):
        super().__init__(scenario, robot, options)
        o = self.options
        self.k_p, self.k_i = o["force_kp"], o["force_ki"]
        self._I_max = o["force_integral_limit_N"] / self.k_i if self.k_i > 0 else 0.0
        self._n_world = self.ctx.push_direction_world
        self._integral_N_s = 0.0
        # lambda_m and Delta of the last step (diagnostics(): only after a step)
        self._measured_N: float
        self._correction_N: float

    def step(
        self, t_s: float, q_rad: np.ndarray, periods: int = 1, wrist_force_N: np.ndarray | None = None
    ) -> np.ndarray:
        """tau [N m] at t [s] from q [rad] and the wrist reading [N], world frame."""
        if wrist_force_N is None:
            raise ValueError("force_feedback needs the wrist force reading (wrist_force_N) at every step")
        row = self.table(t_s)
        lam_m = self._measured_N = float(self._n_world @ wrist_force_N)
        if row.constrained:
            e = row.lambda_d - lam_m
            integral = self._integral_N_s + e * self.period_s * periods
            self._integral_N_s = min(max(integral, -self._I_max), self._I_max)
            delta = self.k_p * e + self.k_i * self._integral_N_s
        else:
            self._integral_N_s, delta = 0.0, 0.0
        self._correction_N = delta
        return self.torque(t_s, q_rad, periods, delta)

    def diagnostics(self) -> dict[str, Any]:
        """The impedance's, and the measured normal force and the loop's correction [N]."""
        return {
            **super().diagnostics(),
            "normal_force_measured_N": self._measured_N,
            "force_correction_N": self._correction_N,
        }
