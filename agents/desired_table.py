"""The desired motion and force of one finger on the control grid, for the baseline controllers.

Everything a baseline (:mod:`agents.impedance`, :mod:`agents.force_feedback`) reads of time at
a step is a pure function of the scenario and of t, as for the paper's law (:mod:`agents.
time_part`): so it is tabulated once at start-up on the grid t_k = k T, k = 0 .. n_steps, from
the same samplers, and a step reads row k. Per row, in the robot's BASE frame:

    x_d, xdot_d, xddot_d    the fingertip centre's desired path (coop.scenario.task_path)
                            [m, m/s, m/s^2]
    q_d, qdot_d, qddot_d    its inverse kinematics (agents.desired) [rad, rad/s, rad/s^2]
    f_d = n lambda_d + f_td the desired force the fingertip applies ON the object [N]: the
                            normal part along the face's inward normal n (lambda_d,
                            coop.scenario.desired_force) and the scenario's tangential share
                            f_td (force.tangential, coop.scenario.tangential_force)
    lambda_d, constrained   the normal part alone [N], and the contact flag (the phase)

A time off the grid (t != k T) is computed when asked, so the table is an optimisation, never
a change of meaning (the per-call path costs about 1 ms, the table lookup about 1 µs).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from agents.desired import JointDesired
from agents.timeline import Timeline
from coop.scenario.desired_force import DesiredForce
from coop.scenario.tangential_force import TangentialForce

if TYPE_CHECKING:
    from agents.robot_context import RobotContext


class DesiredRow(NamedTuple):
    """One step's desired values (module docstring), base frame."""

    x_d: np.ndarray
    xdot_d: np.ndarray
    xddot_d: np.ndarray
    q_d: np.ndarray
    qdot_d: np.ndarray
    qddot_d: np.ndarray
    f_d: np.ndarray
    lambda_d: float
    constrained: bool


class DesiredTable:
    """:class:`DesiredRow` of every step of robot ``ctx.name``; ``table(t)`` is the row of t [s].

    Attributes:
        q_d, qdot_d, qddot_d: (n_steps + 1, n) [rad, rad/s, rad/s^2].
        f_d: (n_steps + 1, 3) [N], base frame; lambda_d: (n_steps + 1,) [N].
        timeline: the path, lambda_d and contact flags on the grid (:class:`agents.timeline.Timeline`).
    """

    def __init__(self, ctx: RobotContext):
        scenario, spec = ctx.scenario, ctx.spec
        self._R_base_world = ctx.R_world_base.T
        force = DesiredForce(scenario.force_segments)
        self.timeline = tl = Timeline(
            scenario, ctx.task_path, force, self._R_base_world, ctx.base_pos_in_world_m
        )
        self.joints = JointDesired(
            ctx.model, ctx.task_path, spec.R_world_base, spec.base_pos_in_world_m, spec.ik_seed_rad
        )
        t = np.arange(tl.n_steps + 1) * tl.T
        self.q_d, self.qdot_d, self.qddot_d = self.joints.tabulate(t, tl.x_d, tl.xdot_d, tl.xddot_d)
        self.normal = ctx.push_direction_base
        self._tangential = TangentialForce(scenario, ctx.name, ctx.task_path)
        f_t = self._tangential.values(t) @ self._R_base_world.T  # zeros for "zero"
        self.lambda_d = tl.lambda_d
        self.f_d = np.ascontiguousarray(self.lambda_d[:, None] * self.normal[None, :] + f_t)

    def __call__(self, t: float) -> DesiredRow:
        tl = self.timeline
        k = tl.index(t)
        if k is None:
            return self.per_call(t)
        return DesiredRow(
            tl.x_d[k], tl.xdot_d[k], tl.xddot_d[k], self.q_d[k], self.qdot_d[k], self.qddot_d[k],
            self.f_d[k], float(self.lambda_d[k]), bool(tl.constrained[k]),
        )  # fmt: skip

    def per_call(self, t: float) -> DesiredRow:
        """The row of any time t [s], computed now (the inverse kinematics warm-started at the
        table's nearest row, as :meth:`agents.time_part.TimeParts.per_call` does)."""
        tl = self.timeline
        k = min(max(round(t / tl.T), 0), tl.n_steps)
        self.joints.warm_start(k * tl.T, self.q_d[k], self.qdot_d[k], self.qddot_d[k])
        d = self.joints.solve(t, *tl.path(t, table=False))
        lam = tl.force(t, table=False)
        f_d = lam * self.normal
        if self._tangential.active:
            f_d = f_d + self._R_base_world @ self._tangential(t)
        return DesiredRow(
            d.x_d, d.xdot_d, d.xddot_d, d.q_d, d.qdot_d, d.qddot_d, f_d, lam, tl.in_contact(t, table=False)
        )
