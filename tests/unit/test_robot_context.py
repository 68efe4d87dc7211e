"""RobotContext, the helpers a controller gets (agents.robot_context): the same desired path,
force, face and q_d as the paper's agent computes, frames that agree, and tables nobody can
change."""

from __future__ import annotations

import numpy as np
import pytest

from agents.controller import ControllerObserver
from agents.controller_api import RobotContext, initial_pose
from agents.controller_loader import own_part
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import resolve_scenario_path

SHORT = load_scenario(resolve_scenario_path("short"))


@pytest.fixture(scope="module", params=SHORT.robot_names)
def pair(request):
    robot = request.param
    mine = own_part(SHORT, robot)
    return RobotContext(mine, robot), ControllerObserver(mine, robot)


def test_the_grid_is_the_papers_agents_bit_for_bit(pair):
    ctx, paper = pair
    parts = paper.time_parts
    for k in (0, 1999, 2000, 3500, 6000):
        t = k * SHORT.control_period_s
        q_d, qdot_d, qddot_d = ctx.desired_joints(t)
        assert q_d.tobytes() == parts.q_d[k].tobytes() and qdot_d.tobytes() == parts.qdot_d[k].tobytes()
        assert qddot_d.tobytes() == parts.qddot_d[k].tobytes()
        assert ctx.desired_force_N(t) == parts.lambda_d[k, 0]
        assert ctx.in_contact(t) == bool(parts.timeline.constrained[k])
        # the paper's is the base frame's turned back (one rounding more); this one the path's own
        assert np.allclose(ctx.desired_tip_world(t)[0], parts.x_d_world[k], rtol=0, atol=1e-15)
    assert ctx.q0_rad.tobytes() == initial_pose(SHORT, ctx.name).tobytes()
    assert np.array_equal(ctx.push_direction_base, paper.face.normal)


def test_off_the_grid_the_same_path_is_solved(pair):
    ctx, _ = pair
    t = 3.2505  # half a period past a grid time
    q_d, _, _ = ctx.desired_joints(t)
    assert np.linalg.norm(ctx.tip_position_world(q_d) - ctx.desired_tip_world(t)[0]) < 1e-11
    x_base, _, _ = ctx.desired_tip_base(t)
    assert np.allclose(
        ctx.R_world_base @ x_base + ctx.base_pos_in_world_m, ctx.desired_tip_world(t)[0], atol=1e-15
    )


def test_the_world_jacobian_is_the_base_one_turned_and_matches_a_difference(pair):
    ctx, _ = pair
    q = ctx.q0_rad + 0.1
    p, J = ctx.tip_jacobian_world(q)
    pb, Jb = ctx.tip_jacobian_base(q)
    assert np.allclose(J, ctx.R_world_base @ Jb) and np.allclose(p, ctx.tip_position_world(q))
    h = 1e-6
    numeric = np.array(
        [
            (ctx.tip_position_world(q + h * e) - ctx.tip_position_world(q - h * e)) / (2 * h)
            for e in np.eye(ctx.n)
        ]
    ).T
    assert np.abs(numeric - J).max() < 1e-8


def test_gravity_holds_the_arm_still(pair):
    ctx, _ = pair
    q = ctx.q0_rad
    zero = np.zeros(ctx.n)
    assert np.array_equal(ctx.gravity_torque_Nm(q), ctx.model.inverse_dynamics(q, zero, zero))
    assert np.abs(ctx.gravity_torque_Nm(q)).max() > 0.1  # not a weightless arm


def test_the_tables_rows_are_read_only(pair):
    ctx, _ = pair
    q_d, _, _ = ctx.desired_joints(1.0)
    with pytest.raises(ValueError):
        q_d[0] = 0.0
    with pytest.raises(ValueError):
        ctx.desired_tip_world(1.0)[0][0] = 0.0


def test_the_tangential_force_is_zero_for_the_paper(pair):
    ctx, _ = pair
    assert np.array_equal(ctx.desired_tangential_force_world_N(3.0), np.zeros(3))


def test_the_model_is_the_scenarios_model_error():
    """mass_scale scales every link's mass, so g(q) (linear in the masses) with it, and
    damping_scale the viscous friction D; C(q, v) v is even in v, so tau(v) - tau(-v) = 2 D v."""
    robot = SHORT.robot_names[0]
    wrong = with_overrides(
        SHORT, **{"robots[0].model_error.mass_scale": 1.25, "robots[0].model_error.damping_scale": 0.5}
    )
    ctx, exact = RobotContext(wrong, robot), RobotContext(SHORT, robot)
    q = ctx.q0_rad + 0.2
    g = exact.gravity_torque_Nm(q)  # (0, -9.58, -8.43) N m measured
    assert np.abs(g).max() > 5.0
    np.testing.assert_allclose(ctx.gravity_torque_Nm(q), 1.25 * g, rtol=1e-12)
    v, zero = np.full(ctx.n, 0.3), np.zeros(ctx.n)
    odd = ctx.model.inverse_dynamics(q, v, zero) - ctx.model.inverse_dynamics(q, -v, zero)
    np.testing.assert_allclose(odd, 2 * 0.5 * exact.model.damping * v, rtol=1e-12)  # (2.4, 2.4, 1.5) exact
