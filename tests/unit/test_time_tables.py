"""Which path a value of time takes: the table at a grid time t_k = k T, the per-call samplers
off the grid or when asked (``table=False``, the independent computation the table is checked
against). agents/timeline.py, the per-call rows of agents/time_part.py and
agents/desired_table.py, ControllerObserver.tangential_force and RobotContext's samplers.

Equal values cannot tell the two paths apart (the table is an optimisation, never a change of
meaning: tests/unit/test_time_part.py and test_desired_table.py compare them). So here one of
the two is made unusable: a per-call sampler replaced by a stand-in that raises (what a grid
time must never call), or a timeline's tables overwritten with NaN and the contact flags
flipped (what a per-call row must never read). Real scenario ``short`` with force.tangential
= "weight_share" (f_td active), real models.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.controller import ControllerObserver
from agents.desired_table import DesiredTable
from agents.robot_context import RobotContext
from coop.scenario import load_scenario, with_overrides
from coop.scenario.tangential_force import TangentialForce
from coop.scenario.task_path import TaskPath
from coop.scenarios import bundled

SHORT = with_overrides(load_scenario(bundled("short")), **{"force.tangential": "weight_share"})
ROBOT = "a465"
T = SHORT.control_period_s
K = 3500  # t = 3.5 s: in contact, on the circle, f_td = m g / 2 up


class Forbidden:
    """A stand-in for a per-call sampler (the task path, the force profile, the scenario's
    phases, the tangential force) that a grid time must not call."""

    def __getattr__(self, name):
        raise AssertionError(f"the per-call sampler was asked for {name} at a grid time")

    def __call__(self, *args):
        raise AssertionError("the per-call sampler was called at a grid time")


def poison(tl) -> None:
    """NaN in every table of timeline ``tl`` and its contact flags flipped: a row read off it
    is seen at once."""
    for name in ("x_d", "xdot_d", "xddot_d", "lambda_d"):
        setattr(tl, name, np.full_like(getattr(tl, name), np.nan))
    tl.constrained = ~tl.constrained


def test_a_grid_time_reads_the_timelines_table_and_table_false_the_samplers():
    c = ControllerObserver(SHORT, ROBOT)
    tl = c.timeline
    t = K * T
    path = [a.copy() for a in tl.path(t, table=False)]
    want = path, tl.force(t, table=False), tl.in_contact(t, table=False)
    assert want[1] == 15.0 and want[2] is True
    samplers = tl._task_path, tl._force, tl._scenario
    tl._task_path = tl._force = tl._scenario = Forbidden()
    for got, row in zip(tl.path(t), (tl.x_d[K], tl.xdot_d[K], tl.xddot_d[K])):
        assert np.shares_memory(got, row)  # the row itself, not a recomputation
    for got, w in zip(tl.path(t), want[0]):
        np.testing.assert_allclose(got, w, rtol=0, atol=1e-15)  # 0 measured (the same samplers)
    assert tl.force(t) == want[1] and tl.in_contact(t) is True
    tl._task_path, tl._force, tl._scenario = samplers
    poison(tl)
    for got, w in zip(tl.path(t, table=False), want[0]):
        np.testing.assert_array_equal(got, w)
    assert tl.force(t, table=False) == want[1] and tl.in_contact(t, table=False) is True


def test_the_papers_per_call_time_part_reads_no_table_of_the_timeline():
    c = ControllerObserver(SHORT, ROBOT)
    want = c.time_parts(K * T)
    poison(c.timeline)
    got = c.time_parts.per_call(K * T)
    assert got.constrained is True
    for f in ("x_d", "xdot_d", "xddot_d"):
        np.testing.assert_allclose(getattr(got.desired, f), getattr(want.desired, f), rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.desired.q_d, want.desired.q_d, rtol=0, atol=1e-10)
    np.testing.assert_allclose(got.lambda_d, want.lambda_d, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.f_t, want.f_t, rtol=0, atol=1e-12)


def test_the_baselines_per_call_row_reads_no_table_of_the_timeline():
    table = DesiredTable(RobotContext(SHORT, ROBOT))
    want = table(K * T)
    assert np.shares_memory(want.q_d, table.q_d)  # a grid time: the table's row itself
    poison(table.timeline)
    got = table.per_call(K * T)
    assert got.constrained is True and got.lambda_d == pytest.approx(15.0, abs=1e-12)
    for f in ("x_d", "xdot_d", "xddot_d", "f_d"):
        np.testing.assert_allclose(getattr(got, f), getattr(want, f), rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.q_d, want.q_d, rtol=0, atol=1e-10)


def test_the_papers_tangential_force_is_the_tables_row_on_the_grid_and_computed_off_it():
    c = ControllerObserver(SHORT, ROBOT)
    table = c.f_td_table
    assert np.shares_memory(c.tangential_force(K * T), table)
    t = (K + 0.5) * T  # off the grid
    want = c.desired.R_base_world @ TangentialForce(SHORT, ROBOT)(t)
    assert np.abs(want).max() == pytest.approx(0.4905, rel=1e-12)  # m g / 2 = 0.1 kg x 9.81 / 2
    np.testing.assert_array_equal(c.tangential_force(t), want)
    assert c.tangential_force(t).shape == (3,)


def test_robot_contexts_samplers_read_the_grid_and_give_the_scenarios_values():
    ctx = RobotContext(SHORT, ROBOT)
    t = K * T
    path = TaskPath(SHORT, ROBOT, ctx.fingertip_radius_m)
    for got, want in zip(ctx.desired_tip_world(t), path(t)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)  # 0 measured: the same sampler
        assert not got.flags.writeable  # a row of the table: nobody may change it
    f_t = ctx.desired_tangential_force_world_N(t)
    np.testing.assert_array_equal(f_t, TangentialForce(SHORT, ROBOT)(t))
    assert f_t[2] == pytest.approx(0.4905, rel=1e-12)
    assert ctx.n_steps == SHORT.n_steps == 6000
    # the face: the fingertip on the desired path in contact touches it (phi = 0)
    assert abs(ctx.face.phi(ctx.desired_tip_base(t)[0])) < 1e-12
    np.testing.assert_array_equal(ctx.face.normal, ctx.push_direction_base)
