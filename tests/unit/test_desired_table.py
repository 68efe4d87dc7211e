"""agents/desired_table.py: the baselines' desired motion and force, tabulated on the grid t_k =
k T and computed per call off it. The per-call path must give the table's row at a grid time
(the table is an optimisation, never a change of meaning), and off the grid the values of
RobotContext's own samplers (the same path, force and inverse kinematics).

Tolerances: x_d, lambda_d, f_d and the flag come from the same closed-form samplers, so they
are equal to 1e-12; q_d and its derivatives are Newton's inverse kinematics, warm-started at
the nearest row, converged to 1e-10 rad (agents/desired.py).

The mutation run of 2026-12-24 found DesiredTable.per_call run by no test of mutmut's
selection (docs/mutation.md): the baselines' agents step on the grid.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.desired_table import DesiredTable
from agents.robot_context import RobotContext
from coop.scenario import load_scenario
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))
#: short with heavy's settings: force.tangential = "dynamics_share" (a non-zero f_td)
HEAVY_SHORT = load_scenario(bundled("heavy_short"))


def _close(a, b, atol: float) -> None:
    np.testing.assert_allclose(np.asarray(a, float), np.asarray(b, float), rtol=0, atol=atol)


@pytest.mark.parametrize("scenario", [SHORT, HEAVY_SHORT], ids=["short", "heavy_short"])
@pytest.mark.parametrize("robot", ["a465", "a255"])
@pytest.mark.parametrize("t", [0.0, 1.0, 2.0, 2.5, 3.25, 4.5, 6.0])  # every phase, and the end
def test_the_per_call_row_of_a_grid_time_is_the_tables_row(scenario, robot, t):
    table = DesiredTable(RobotContext(scenario, robot))
    row, now = table(t), table.per_call(t)
    assert table.timeline.index(t) is not None  # t is on the grid: the table answered
    for name in ("x_d", "xdot_d", "xddot_d", "f_d"):
        _close(getattr(now, name), getattr(row, name), 1e-12)
    for name in ("q_d", "qdot_d", "qddot_d"):
        _close(getattr(now, name), getattr(row, name), 1e-9)
    assert now.lambda_d == pytest.approx(row.lambda_d, abs=1e-12)
    assert now.constrained is row.constrained


@pytest.mark.parametrize("scenario", [SHORT, HEAVY_SHORT], ids=["short", "heavy_short"])
@pytest.mark.parametrize("t", [0.5004, 2.2503, 3.6001, 4.9997])
def test_off_the_grid_a_row_is_robot_contexts_samplers_at_that_time(scenario, t):
    ctx = RobotContext(scenario, "a465")
    table = DesiredTable(ctx)
    assert table.timeline.index(t) is None  # off the grid: computed now
    row = table(t)
    for got, want in zip((row.x_d, row.xdot_d, row.xddot_d), ctx.desired_tip_base(t)):
        _close(got, want, 1e-12)
    for got, want in zip((row.q_d, row.qdot_d, row.qddot_d), ctx.desired_joints(t)):
        _close(got, want, 1e-8)
    lam = ctx.desired_force_N(t)
    f_t_base = ctx.R_world_base.T @ ctx.desired_tangential_force_world_N(t)
    assert row.lambda_d == pytest.approx(lam, abs=1e-12) and row.constrained is ctx.in_contact(t)
    _close(row.f_d, lam * ctx.push_direction_base + f_t_base, 1e-12)
    if scenario is HEAVY_SHORT and 2.0 <= t < 4.0:  # lift and circles: the box's share is in it
        assert np.linalg.norm(f_t_base) > 0.1


def test_between_two_rows_the_desired_values_lie_near_both():
    """Half a period after a grid time, the path has moved by about xdot_d T / 2 (a Taylor
    bound with the measured acceleration): per_call is the path at t, not a neighbour's row."""
    ctx = RobotContext(SHORT, "a255")
    table = DesiredTable(ctx)
    T = SHORT.control_period_s
    k = round(3.2 / T)  # in the circles: the path moves
    mid, a, b = table((k + 0.5) * T), table(k * T), table((k + 1) * T)
    step = np.linalg.norm(b.x_d - a.x_d)
    assert step > 1e-6  # it moves (measured 6.3e-5 m a period)
    assert np.linalg.norm(mid.x_d - (a.x_d + b.x_d) / 2) < 1e-3 * step + 1e-9
    assert np.linalg.norm(mid.x_d - a.x_d) == pytest.approx(step / 2, rel=1e-2)
