"""What a control step needs of time alone, for every step of the run, at start-up.

The desired trajectory q_d, qdot_d, qddot_d (:mod:`agents.desired`), the contact flag, and in
contact the constrained velocity and acceleration along the path pdot_d = -n . xdot_d and
pddot_d = -n . xddot_d (p = phi(q) of (2), n the face's inward normal), lambda_d, phi(x_d) and
f_td are pure functions of the scenario and of t. They are computed once, as arrays on the
timeline's grid t_k = k T (:class:`agents.timeline.Timeline`), so that a step reads row k
instead of solving the inverse kinematics (about 20 µs a step from Python, measured).

A time off the grid (t != k T, or beyond the scenario's end) is computed when asked, by the
per-call path: the table is an optimisation, never a change of meaning.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from agents.desired import DesiredState

if TYPE_CHECKING:
    from agents.constraint import FaceConstraint
    from agents.desired import JointDesired
    from agents.timeline import Timeline


class TimePart(NamedTuple):
    """What one step needs that depends on time alone: the desired trajectory, the contact
    flag and, in contact, pdot_d, pddot_d (the constrained velocity [m/s] and acceleration
    [m/s^2] along the path, p = phi(q) of (2); 0.0 in free motion), lambda_d [N], phi(x_d)
    [m] and f_td [N] (base frame, or None), and x_d in the world frame for the diagnostics."""

    desired: DesiredState
    constrained: bool
    pdot_d: float
    pddot_d: float
    lambda_d: np.ndarray
    phi_d: float
    f_t: np.ndarray | None
    x_d_world: np.ndarray


class TimeParts:
    """:class:`TimePart` of every step, tabulated; ``time_parts(t)`` is the one of time t [s].

    Args:
        timeline: the finger's path, force and contact flags on the grid.
        desired: its joint trajectory (tabulated here; its per-call path serves off-grid times).
        face: its contact face (base frame).
        f_t: the desired tangential force on the grid (N+1, 3), base frame, or None ("zero").
        tangential_at: t -> f_td(t) [N], base frame, for off-grid times (used if f_t is given).
    """

    def __init__(
        self,
        timeline: Timeline,
        desired: JointDesired,
        face: FaceConstraint,
        f_t: np.ndarray | None,
        tangential_at=None,
    ):
        self.timeline, self.desired, self.face = timeline, desired, face
        self._f_t, self._tangential_at = f_t, tangential_at
        tl = timeline
        t = np.arange(tl.n_steps + 1) * tl.T
        self.q_d, self.qdot_d, self.qddot_d = desired.tabulate(t, tl.x_d, tl.xdot_d, tl.xddot_d)
        n = face.normal
        # Row-wise forms of the per-call ones below (x @ M is M^T x for each row).
        self.x_d_world = tl.x_d @ desired.R_base_world + desired.base_pos
        self.pdot_d = -(tl.xdot_d @ n)
        self.pddot_d = -(tl.xddot_d @ n)
        self.phi_d = face.offset_m - tl.x_d @ n
        self.lambda_d = tl.lambda_d[:, None]
        self._zero1 = np.zeros(1)

    def __call__(self, t: float) -> TimePart:
        tl = self.timeline
        k = tl.index(t)
        if k is None:
            return self.per_call(t)
        d = DesiredState(tl.x_d[k], tl.xdot_d[k], tl.xddot_d[k], self.q_d[k], self.qdot_d[k], self.qddot_d[k])
        if not tl.constrained[k]:
            return TimePart(d, False, 0.0, 0.0, self._zero1, 0.0, None, self.x_d_world[k])
        return TimePart(
            d,
            True,
            float(self.pdot_d[k]),
            float(self.pddot_d[k]),
            self.lambda_d[k],
            float(self.phi_d[k]),
            None if self._f_t is None else self._f_t[k],
            self.x_d_world[k],
        )

    def per_call(self, t: float) -> TimePart:
        """The TimePart of any time t [s], computed now (the inverse kinematics warm-started
        at the table's nearest row, which keeps its elbow branch)."""
        tl, desired = self.timeline, self.desired
        k = min(max(round(t / tl.T), 0), tl.n_steps)
        desired.warm_start(k * tl.T, self.q_d[k], self.qdot_d[k], self.qddot_d[k])
        d = desired.solve(t, *tl.path(t, table=False))
        x_d_world = desired.R_base_world.T @ d.x_d + desired.base_pos
        if not tl.in_contact(t, table=False):
            return TimePart(d, False, 0.0, 0.0, self._zero1, 0.0, None, x_d_world)
        n = self.face.normal
        f_t = None if self._f_t is None else self._tangential_at(t)  # type: ignore[misc]
        return TimePart(
            d,
            True,
            -float(n @ d.xdot_d),
            -float(n @ d.xddot_d),
            np.array([tl.force(t, table=False)]),
            self.face.phi(d.x_d),
            f_t,
            x_d_world,
        )
