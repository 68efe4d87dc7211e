"""agents/time_part.py: the tabulated TimePart of a step equals the one computed when asked.

The table (TimeParts, at start-up, batched inverse kinematics) and the per-call path (the
per-step Newton of JointDesired.solve) are two computations of the same functions of time. At
every 250th step of the short scenario with force.tangential = "weight_share" (so f_td is
active), both robots, free motion and contact: q_d agree to 1e-10 rad (each is within
1e-12 m of x_d; measured 3.1e-12 rad or less), qdot_d to 1e-10 rad/s, qddot_d to 1e-9
rad/s^2, and the rest (the path, flags, pdot_d, pddot_d, lambda_d, phi_d, f_td, x_d in the
world) to 1e-12. An off-grid time takes the per-call path.
"""

import numpy as np
import pytest

from agents.controller import ControllerObserver
from coop.scenario import load_scenario
from coop.scenario.overrides import with_overrides
from coop.scenarios import bundled

SHORT = with_overrides(load_scenario(bundled("short")), **{"force.tangential": "weight_share"})
TOL = {"q_d": 1e-10, "qdot_d": 1e-10, "qddot_d": 1e-9}


@pytest.mark.parametrize("robot", SHORT.robot_names)
def test_table_equals_the_per_call_path(robot):
    c = ControllerObserver(SHORT, robot)
    parts, T = c.time_parts, SHORT.control_period_s
    seen, f_t_max = set(), 0.0
    for k in range(0, SHORT.n_steps + 1, 250):
        t = k * T
        got, want = parts(t), parts.per_call(t)
        assert got.constrained == want.constrained
        seen.add(got.constrained)
        for f in ("x_d", "xdot_d", "xddot_d", "q_d", "qdot_d", "qddot_d"):
            np.testing.assert_allclose(
                getattr(got.desired, f), getattr(want.desired, f), rtol=0, atol=TOL.get(f, 1e-12), err_msg=f
            )
        for f in ("pdot_d", "pddot_d", "lambda_d", "phi_d", "x_d_world"):
            np.testing.assert_allclose(getattr(got, f), getattr(want, f), rtol=0, atol=1e-12, err_msg=f)
        if got.constrained:
            np.testing.assert_allclose(got.f_t, want.f_t, rtol=0, atol=1e-12)
            f_t_max = max(f_t_max, float(np.abs(got.f_t).max()))
    assert seen == {False, True}
    assert f_t_max > 0.4  # the weight share once the box is lifted: m g / 2 = 0.4905 N


def test_off_grid_time_takes_the_per_call_path():
    c = ControllerObserver(SHORT, SHORT.robot_names[0])
    t = 3.5 + 0.3 * SHORT.control_period_s
    assert c.timeline.index(t) is None
    got = c.time_parts(t)
    np.testing.assert_allclose(got.desired.x_d, c.timeline.path(t, table=False)[0], rtol=0, atol=1e-15)
    residual = np.linalg.norm(c.model.tip_position(got.desired.q_d) - got.desired.x_d)
    assert residual < 1e-12


def test_tabulating_leaves_the_per_call_warm_start_as_it_was():
    """JointDesired.tabulate solves its seeds with solve(), then puts solve()'s warm start
    back: after the table (made at construction) it is a fresh one's, at the IK seed, with no
    time solved yet."""
    for robot in SHORT.robot_names:
        desired = ControllerObserver(SHORT, robot).desired
        q_last, qdot_last, qddot_last, t_last, J_inv_last = desired._warm_state()
        np.testing.assert_array_equal(q_last, SHORT.robot(robot).ik_seed_rad)
        assert t_last is None and J_inv_last is None
        assert not qdot_last.any() and not qddot_last.any()
