"""The signals of one finger that depend on time alone, tabulated at the control steps.

The desired fingertip path x_d(t), xdot_d(t), xddot_d(t) (:mod:`coop.scenario.task_path`, world frame,
moved into the base frame here), the desired force lambda_d(t) (:mod:`coop.scenario.desired_force`)
and whether the finger is in contact are pure functions of the scenario and of t. The
controller asks for them at t_k = k T every step, so they are computed once, for every k,
with the vectorised samplers (a few ms at start-up for the paper's 90 000 steps) instead of
through Python's per-call path at every step (about 30 µs a step, measured; BENCHMARKS.md).

A time that is not on the grid (t != k T, or k beyond the scenario's end) falls back to the
per-call path, so the table is an optimisation and never a change of meaning.
"""

from __future__ import annotations

import numpy as np

from coop.scenario.desired_force import DesiredForce
from coop.scenario.task_path import TaskPath


class Timeline:
    """x_d, xdot_d, xddot_d (base frame [m, m/s, m/s^2]), lambda_d [N] and the contact flag
    at t_k = k T, k = 0 .. n_steps.

    Args:
        scenario: the scenario (control period T [s], duration, phases).
        task_path: the finger's fingertip path (world frame).
        force: the desired force profile.
        R_base_world: rotation from the world frame to the base frame.
        base_pos: base origin in the world [m].
    """

    def __init__(self, scenario, task_path: TaskPath, force: DesiredForce, R_base_world, base_pos):
        self.T = scenario.control_period_s
        self.n_steps = scenario.n_steps
        t = np.arange(self.n_steps + 1) * self.T
        x, xd, xdd = task_path.sample(t)
        R = np.asarray(R_base_world, dtype=float)
        # Row-wise R @ v, written as v @ R.T: one matmul for all steps.
        self.x_d = np.ascontiguousarray((x - base_pos) @ R.T)
        self.xdot_d = np.ascontiguousarray(xd @ R.T)
        self.xddot_d = np.ascontiguousarray(xdd @ R.T)
        self.lambda_d = force.values(t)
        # Scenario.phase_at: the last phase that started at or before t (the first before it).
        starts = np.array([ph.start_s for ph in scenario.phases])
        flags = np.array([ph.constrained for ph in scenario.phases])
        self.constrained = flags[np.maximum(np.searchsorted(starts, t, side="right") - 1, 0)]
        self._task_path, self._force, self._scenario = task_path, force, scenario
        self._R, self._base_pos = R, np.asarray(base_pos, dtype=float)

    def index(self, t: float) -> int | None:
        """k if t is the grid time k T of a tabulated step, else None."""
        k = round(t / self.T)
        return k if 0 <= k <= self.n_steps and k * self.T == t else None

    # ``table=False``: the per-call path even at a grid time (an independent computation, for
    # :meth:`agents.time_part.TimeParts.per_call` and its test against the table).

    def path(self, t: float, table: bool = True):
        """(x_d, xdot_d, xddot_d) at t, base frame, from the table or the per-call path."""
        k = self.index(t) if table else None
        if k is not None:
            return self.x_d[k], self.xdot_d[k], self.xddot_d[k]
        x, xd, xdd = self._task_path(t)
        R = self._R
        return R @ (x - self._base_pos), R @ xd, R @ xdd

    def force(self, t: float, table: bool = True) -> float:
        """lambda_d(t) [N]."""
        k = self.index(t) if table else None
        return float(self.lambda_d[k]) if k is not None else self._force(t)

    def in_contact(self, t: float, table: bool = True) -> bool:
        """Whether the scenario's phase at t is constrained (the paper's contact phases)."""
        k = self.index(t) if table else None
        return bool(self.constrained[k]) if k is not None else self._scenario.constrained_at(t)
