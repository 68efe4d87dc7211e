"""agents/feedforward.py: tau_ff on the grid is the law (11) on the desired path, and the
horizon is its change from step k (closed forms on the table).

On the path (q = q_hat = q_d, qdot_hat = qdot_o = qdot_d, p = p_d), the references (5) and (7)
give qdot_r = qdot_d and qddot_r_hat = qddot_d, and (11) is its feedforward. Checked at every
100th step of the short scenario with force.tangential = "weight_share" (f_td active), free
motion and contact, both robots: the table against control_torque at (q_d, qdot_d, qddot_d) to
1e-12 N m, and against the references and the law run as a step runs them to 1e-9 N m (the
inverse kinematics leaves p(q_d) within 1e-12 m of x_d, which beta and Lambda amplify).
"""

import numpy as np
import pytest

from agents import feedforward, reference
from agents.constraint import OneContact, free_motion
from agents.controller import ControllerObserver
from agents.feedforward import AHEAD_SAMPLES, AHEAD_STRIDE, Horizon, feedforward_table
from agents.law import contact_point_jacobian, control_torque
from coop.scenario import load_scenario
from coop.scenario.overrides import with_overrides
from coop.scenarios import bundled

SHORT = with_overrides(load_scenario(bundled("short")), **{"force.tangential": "weight_share"})
#: dynamics_share feeds f_td forward at the contact point (agents.law.contact_point_jacobian).
DYNAMICS = with_overrides(SHORT, **{"force.tangential": "dynamics_share", "object.mass_kg": 2.0})


@pytest.fixture(
    scope="module",
    params=[(s, r) for s in (SHORT, DYNAMICS) for r in s.robot_names],
    ids=lambda p: f"{p[0].force_tangential}-{p[1]}",
)
def controller(request):
    c = ControllerObserver(*request.param)
    return c, feedforward_table(c)


def test_the_table_is_the_law_on_the_desired_path(controller):
    c, table = controller
    parts, m = c.time_parts, c.model
    seen = set()
    for k in range(0, SHORT.n_steps + 1, 100):
        w = parts(k * SHORT.control_period_s)
        d = w.desired
        seen.add(w.constrained)
        if w.constrained:
            p, J, Jdot, J_w = m.tip_jacobian_and_rate(d.q_d, d.qdot_d, angular=True)
            o = OneContact(c.face.row(J), c.face.row(Jdot))
            delta_p, pdot = c.face.phi(p) - w.phi_d, float(o.j @ d.qdot_d)
            if c.f_td_lever is not None:  # f_td acts at the contact point
                J = contact_point_jacobian(J, J_w, c.f_td_lever)
        else:
            J, o, delta_p, pdot = None, free_motion(m.n), 0.0, 0.0
        direct = control_torque(m, d.q_d, d.qdot_d, d.qddot_d, d.qdot_d, c.K_R, o.J_phi, w.lambda_d, J, w.f_t)
        np.testing.assert_allclose(table[k], direct, rtol=0, atol=1e-12)
        qdot_r, qddot_r = reference.qdot_r_and_qddot_r_hat(
            o, d.q_d, d.qdot_d, d.qddot_d, d.q_d, d.qdot_d, c.Lambda,
            w.pdot_d, w.pddot_d, pdot, c.beta, delta_p,
        )  # fmt: skip
        stepped = control_torque(m, d.q_d, qdot_r, qddot_r, d.qdot_d, c.K_R, o.J_phi, w.lambda_d, J, w.f_t)
        np.testing.assert_allclose(table[k], stepped, rtol=0, atol=1e-9)
    assert seen == {False, True}


def test_the_horizon_is_the_tables_change_from_step_k(controller):
    _, table = controller
    h = Horizon(table)
    assert (h.stride, h.samples) == (AHEAD_STRIDE, AHEAD_SAMPLES)
    k = 2500
    got = h.ahead(k)
    assert got.shape == (AHEAD_SAMPLES, table.shape[1])
    for i in range(AHEAD_SAMPLES):
        np.testing.assert_array_equal(got[i], table[k + (i + 1) * AHEAD_STRIDE] - table[k])
    end = len(table) - 1
    tail = h.ahead(end - 15)  # past the end of the run the last row holds
    np.testing.assert_array_equal(tail[0], table[end - 5] - table[end - 15])
    np.testing.assert_array_equal(tail[1:], np.broadcast_to(table[end] - table[end - 15], tail[1:].shape))


def test_a_model_the_batch_refuses_gets_the_same_table_row_by_row(controller, monkeypatch):
    """The per-row fallback (Pinocchio's Jacobians at each contact row) for a model that is not
    a serial revolute chain; the stand-in below refuses as BatchKinematics refuses one."""
    c, table = controller

    class Refuses:
        def __init__(self, model):
            raise feedforward.NotASerialRevoluteChain("a stand-in for a model that is not a serial chain")

    monkeypatch.setattr(feedforward, "BatchKinematics", Refuses)
    # the same Jacobians by another route: 4.4e-15 to 7.1e-15 N m apart (measured)
    np.testing.assert_allclose(feedforward_table(c), table, rtol=0, atol=1e-14)


def test_the_horizon_clamps_k_and_its_rows_to_the_table():
    """On a table whose row k is (k^2, 2 k^2) (no two rows change alike), the horizon from k
    is row min(k + i s, last) - row k, and k itself is clamped to the table."""
    table = (np.arange(40.0) ** 2)[:, None] * np.array([1.0, 2.0])
    h = Horizon(table, stride=3, samples=4)

    def want(k: int) -> np.ndarray:
        return np.array([table[min(k + 3 * i, 39)] - table[k] for i in range(1, 5)])

    np.testing.assert_array_equal(h.ahead(0), [[9.0, 18.0], [36.0, 72.0], [81.0, 162.0], [144.0, 288.0]])
    np.testing.assert_array_equal(h.ahead(-5), want(0))  # before the start: from row 0
    np.testing.assert_array_equal(h.ahead(33), want(33))  # rows past 39 hold row 39
    assert h.ahead(33)[2:].tolist() == [[39.0**2 - 33.0**2, 2 * (39.0**2 - 33.0**2)]] * 2
    np.testing.assert_array_equal(h.ahead(39), np.zeros((4, 2)))
    np.testing.assert_array_equal(h.ahead(45), np.zeros((4, 2)))  # past the end: the last row
