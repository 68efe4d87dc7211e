"""What the paper's controller-observer takes from its scenario when it is built
(agents.controller.ControllerObserver.__init__), and how it reads its time parts: the agent's
model error (both scales), the tangential force's lever for "dynamics_share" (the fingertip
radius along the face normal, f_td acting at the contact point, not at the sphere's centre),
and a grid time read from the table (agents.time_part.TimeParts: no inverse kinematics then).
Real models, real scenarios ``short`` and ``heavy_short``; no simulation.
"""

from __future__ import annotations

import numpy as np

from agents.controller import ControllerObserver
from agents.robot_model import RobotModel
from coop import models
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))
ROBOT = "a465"


def test_the_agents_model_carries_both_scales_of_its_model_error():
    sc = with_overrides(
        SHORT, **{"robots[0].model_error.mass_scale": 1.2, "robots[0].model_error.damping_scale": 1.5}
    )
    c = ControllerObserver(sc, ROBOT)
    true = RobotModel(SHORT.robot(ROBOT).model)
    assert (c.name, c.model.mass_scale, c.model.damping_scale) == (ROBOT, 1.2, 1.5)
    np.testing.assert_allclose(c.model.damping, 1.5 * true.damping, rtol=1e-15)
    assert np.abs(true.damping).max() > 0  # the arm has viscous friction to scale


def test_dynamics_share_puts_f_td_at_the_contact_point_and_the_others_at_the_centre():
    heavy = load_scenario(bundled("heavy_short"))
    c = ControllerObserver(heavy, ROBOT)
    assert c.tangential.kind == "dynamics_share"
    radius_m = models.fingertip_radius_m(heavy.robot(ROBOT).model)
    np.testing.assert_array_equal(c.f_td_lever, radius_m * c.face.normal)
    assert radius_m > 0 and np.linalg.norm(c.face.normal) == 1.0
    assert ControllerObserver(SHORT, ROBOT).f_td_lever is None  # short: tangential "zero"
    # f_td on the timeline's grid, one row a step from t = 0 to the end, base frame
    T, n_steps = heavy.control_period_s, heavy.n_steps
    assert c.f_td_table.shape == (n_steps + 1, 3)
    for k in (0, n_steps // 2, n_steps):
        f_td_base_N = c.desired.R_base_world @ c.tangential(k * T)  # the profile, rotated
        np.testing.assert_allclose(c.f_td_table[k], f_td_base_N, rtol=1e-12, atol=1e-15)


def test_a_grid_time_reads_the_table_itself():
    c = ControllerObserver(SHORT, ROBOT)
    T, tp = SHORT.control_period_s, c.time_parts
    for k in (0, 1990, 2500):
        part = tp(k * T)
        assert np.shares_memory(part.desired.q_d, tp.q_d), k  # a row of the table, not a new solve
        np.testing.assert_array_equal(part.desired.q_d, tp.q_d[k])
