"""The built-in ``impedance``: a decentralized Cartesian impedance at the fingertip, with the
desired force fed forward. What a practitioner builds without the paper: no observer, no force
sensing, the joint velocity from a filtered backward difference of the measured q.

The law, in the robot's BASE frame (every vector below; the agent turns the scenario's world
data into it once, :mod:`agents.desired_table`), at each control period:

    v       = the filtered backward difference of q (agents.velocity.DifferenceVelocity):
              v_k = a v_{k-1} + (1 - a) (q_k - q_{k-1}) / T, a = exp(-2 pi f_c T)      [rad/s]
    e       = x_d(t) - p(q)                     fingertip centre's position error      [m]
    edot    = xdot_d(t) - J(q) v                its velocity error                     [m/s]
    F       = K e + D edot                      the impedance's force on the fingertip [N]
    f_d     = n lambda_d(t) + f_td(t)           the desired force ON the object        [N]
    tau     = tau_ff + J(q)^T F + J_c(q)^T f_d                                         [N m]

with p(q) and J = dp/dq the fingertip centre and its 3 x n position Jacobian (Pinocchio, the
robot's model with the scenario's model error: what the agent believes), n the contact face's
inward normal (the push direction), lambda_d the desired normal force and f_td the scenario's
tangential share (force.tangential: zero, the weight share or the dynamics share,
:mod:`coop.scenario.tangential_force`). f_d acts at the contact point c = p + r n on the
fingertip sphere (radius r), whose Jacobian is J_c = J - [r n]x J_w (:func:`agents.law.
contact_point_jacobian`, J_w the tool's angular Jacobian): J_c^T n = J^T n, so only the
tangential share's moment about the centre differs from J^T f_d. The feedforward tau_ff is

    "gravity":  g(q)                                                               [N m]
    "model":    H(q) qddot_d + C(q, qdot_d) qdot_d + D_f qdot_d + g(q)               [N m]

(the default; D_f the viscous joint friction), along the desired joint path q_d(t) of the
inverse kinematics of x_d(t). K = k I [N/m] and D = d I [N s/m] are isotropic. An arm of
n > 3 joints also holds its posture in J's null space:
+ (I - J^T J^+T) (K_q (q_d - q) + D_q (qdot_d - v)), J^+ = J^T (J J^T)^-1.

The desired force enters as a feedforward only, as in the paper's law (11): nothing measures
it. In contact the fingertip cannot follow x_d into the object, so the normal force is
lambda_d + n . F: the impedance's own error along n (the contact's sink, the path's errors)
adds to it.

Gains (``robots[i].controller_options``, each optional): ``stiffness_N_m`` (k),
``damping_N_s_m`` (d), ``velocity_cutoff_hz`` (f_c, 0: the raw difference), ``feedforward``
("model" or "gravity"), and for n > 3 ``posture_stiffness_Nm_rad`` (K_q) and
``posture_damping_Nms_rad`` (D_q). The defaults, k = 5000 N/m, d = 25 N s/m, f_c = 20 Hz and
"model", were chosen by measurement on ``short`` in process (2026-12-24; the worse arm's force
RMS error [N] / tracking RMS [mm]; README "The baselines"):

- k trades force for tracking (d = 50, f_c = 50 Hz, ideal encoders): 1000 N/m 0.039 / 0.51,
  3000 0.10 / 0.18, 10000 0.33 / 0.068, 30000 0.96 / 0.047. The contact's sink and the path's
  errors along n cost k times their depth in normal force. k = 5000 (0.167 / 0.112) tracks as
  the paper's law does on short (0.129 / 0.099 mm);
- d costs nothing with ideal encoders (0.167-0.168 N for d = 0 to 100) and costs force under
  200 counts/deg + 1e-4 rad of noise (d = 0: 0.242 N; 25 at 20 Hz: 0.287; 25 at 50 Hz: 0.353;
  50 at 20 Hz: 0.349; 100 at 20 Hz: 0.505), but without it a torque delay of 2 periods rings
  (d = 0: 0.311 N, 0.266 mm; d = 25: 0.176 N, 0.111 mm): d = 25 N s/m at f_c = 20 Hz;
- "gravity" alone: 0.854 N / 0.305 mm, the joints' viscous friction along the path uncompensated.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from agents.batch_kinematics import BatchKinematics, NotASerialRevoluteChain, skew
from agents.desired_table import DesiredRow, DesiredTable
from agents.robot_context import RobotContext
from agents.velocity import DifferenceVelocity

if TYPE_CHECKING:
    from coop.scenario import Scenario

FEEDFORWARDS = ("model", "gravity")

#: The options and their defaults (module docstring; measured, README "The baselines").
DEFAULTS: dict[str, Any] = {
    "stiffness_N_m": 5000.0,
    "damping_N_s_m": 25.0,
    "velocity_cutoff_hz": 20.0,
    "feedforward": "model",
    "posture_stiffness_Nm_rad": 20.0,
    "posture_damping_Nms_rad": 2.0,
}


def read_options(options: Mapping[str, Any], defaults: Mapping[str, Any]) -> dict[str, Any]:
    """``defaults`` updated with ``options``; ValueError naming an unknown or wrong option."""
    unknown = sorted(set(options) - set(defaults))
    if unknown:
        raise ValueError(f"unknown option {', '.join(unknown)}; the options are {', '.join(defaults)}")
    out = dict(defaults)
    for key, value in options.items():
        want = defaults[key]
        if isinstance(want, str):
            if value not in FEEDFORWARDS:
                raise ValueError(f"option {key} = {value!r}: use one of {', '.join(FEEDFORWARDS)}")
        elif isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
            raise ValueError(f"option {key} = {value!r}: write a number >= 0")
        out[key] = value if isinstance(want, str) else float(value)
    return out


class ImpedanceController:
    """The law of the module docstring for robot ``robot`` of ``scenario``."""

    #: The options and their defaults; a subclass extends them.
    defaults: Mapping[str, Any] = DEFAULTS

    def __init__(self, scenario: Scenario, robot: str, options: Mapping[str, Any]):
        o = self.options = read_options(options, self.defaults)
        self.ctx = ctx = RobotContext(scenario, robot)
        self.model, self.n, self.period_s = ctx.model, ctx.n, ctx.period_s
        self.k, self.d = o["stiffness_N_m"], o["damping_N_s_m"]
        self.K_q, self.D_q = o["posture_stiffness_Nm_rad"], o["posture_damping_Nms_rad"]
        self.model_feedforward = o["feedforward"] == "model"
        self.table = DesiredTable(ctx)
        # J_c = J - [r n]x J_w, the contact point's Jacobian (agents.law.contact_point_jacobian)
        self._lever_x = skew(ctx.fingertip_radius_m * ctx.push_direction_base)
        self._zero = np.zeros(self.n)
        self.velocity: DifferenceVelocity | None = None  # from the first measurement: at rest
        self._row: DesiredRow | None = None
        # v, F and e of the last step (recorded(), diagnostics(): only after a step)
        self._v: np.ndarray
        self._F: np.ndarray
        self._e: np.ndarray

    def step(self, t_s: float, q_rad: np.ndarray, periods: int = 1) -> np.ndarray:
        """tau [N m] at t [s] from the measured q [rad] (module docstring)."""
        return self.torque(t_s, q_rad, periods, 0.0)

    def torque(self, t_s: float, q_rad: np.ndarray, periods: int, normal_extra_N: float) -> np.ndarray:
        """The law, with ``normal_extra_N`` [N] more of desired force along n (a force loop's
        correction, :mod:`agents.force_feedback`; 0 here)."""
        q = np.asarray(q_rad, dtype=float)
        if self.velocity is None:
            self.velocity = DifferenceVelocity(q, self.period_s, self.options["velocity_cutoff_hz"])
        v = self._v = self.velocity.estimate(q, None, periods).qdot_hat
        row = self._row = self.table(t_s)
        p, J, J_w = self.model.tip_jacobians(q)
        e = self._e = row.x_d - p
        F = self._F = self.k * e + self.d * (row.xdot_d - J @ v)
        f_d = row.f_d + normal_extra_N * self.table.normal
        if self.model_feedforward:
            tau = self.model.inverse_dynamics(q, row.qdot_d, row.qddot_d)
        else:
            tau = self.model.inverse_dynamics(q, self._zero, self._zero)
        tau = tau + J.T @ F + (J - self._lever_x @ J_w).T @ f_d
        if self.n > 3:  # the posture, in J's null space
            J_pinv = J.T @ np.linalg.inv(J @ J.T)
            tau = tau + (np.eye(self.n) - J.T @ J_pinv.T) @ (
                self.K_q * (row.q_d - q) + self.D_q * (row.qdot_d - v)
            )
        return tau

    def recorded(self) -> tuple[np.ndarray, np.ndarray]:
        """The velocity estimate v [rad/s] and q_d [rad] of the last step (truth.npz)."""
        return self._v, self._row.q_d  # type: ignore[union-attr]  # after a step

    def diagnostics(self) -> dict[str, Any]:
        """The fingertip's error x_d - p [mm] and the force commanded along n [N], world frame."""
        row = self._row
        assert row is not None, "diagnostics() before the first step"
        R = self.ctx.R_world_base
        return {
            "tip_error_mm": 1000.0 * (R @ self._e),
            "normal_force_cmd_N": float(self.table.normal @ (self._F + row.f_d)),
            "lambda_d_N": row.lambda_d,
        }

    def feedforward(self) -> np.ndarray:
        """The law along the desired path (e = edot = 0, q = q_d): tau_ff(q_d) + J_c^T f_d at
        every t_k, (n_steps + 1, n) [N m], for the real-time horizon (agents.feedforward)."""
        tb, model = self.table, self.model
        q_d = tb.q_d
        zero = np.zeros_like(q_d)
        qdot, qddot = (tb.qdot_d, tb.qddot_d) if self.model_feedforward else (zero, zero)
        tau = np.array([model.inverse_dynamics(q, v, a) for q, v, a in zip(q_d, qdot, qddot)])
        try:
            _, J, J_w = BatchKinematics(model).tip_jacobian(q_d, angular=True)
        except NotASerialRevoluteChain:
            rows3 = [model.tip_jacobians(q) for q in q_d]
            J, J_w = np.array([r[1] for r in rows3]), np.array([r[2] for r in rows3])
        return tau + np.einsum("kij,ki->kj", J - self._lever_x @ J_w, tb.f_d)
