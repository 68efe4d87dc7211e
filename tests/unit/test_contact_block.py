"""The contact block on Python floats (agents/contact_block.py) against the numpy reference:
Property 5 with one contact (agents.constraint.OneContact), (5) and (7)
(agents.reference.qdot_r and qddot_r_hat, each formed on its own) and the contact terms of (11)
(agents.law.control_torque less its inverse dynamics).

On random states (seeded) of 3 and 7 joints, each output agrees to 1e-12 (absolute; the
values are of order 1 to 100; the differences measured are 5.7e-14 at most). Then whole steps of
the controller-observer: the torque with the float block against the torque with the reference
(``float_contact_block = False``), along the desired path of three scenarios in contact with
measurement noise (the paper's arms, the Pandas, and dynamics_share's contact-point feedforward):
1e-12 N m (measured: 7.1e-15 at most here, 1.4e-14 over 2000 steps of the paper and panda).
"""

from __future__ import annotations

import numpy as np
import pytest

from agents import reference
from agents.constraint import FaceConstraint, OneContact
from agents.contact_block import ContactBlock
from agents.controller import ControllerObserver
from coop.scenario import load_scenario
from coop.scenarios import resolve_scenario_path

TOL = 1e-12


def _random_case(rng, n: int) -> dict:
    normal = rng.normal(size=3)
    c = {k: rng.normal(size=n) for k in ("q_d", "qdot_d", "qddot_d", "q_hat", "qdot_hat", "qdot_o")}
    c.update(J=rng.normal(size=(3, n)), Jdot=rng.normal(size=(3, n)), p_tip=rng.normal(size=3))
    c.update(
        face=FaceConstraint(normal=normal / np.linalg.norm(normal), offset_m=float(rng.normal())),
        Lambda=float(rng.uniform(1, 30)),
        beta=float(rng.uniform(1, 30)),
        K_R=rng.uniform(0.5, 5, size=n),
        pdot_d=float(rng.normal()),
        pddot_d=float(rng.normal()),
        phi_d=float(rng.normal()),
        lambda_d=float(rng.uniform(0, 10)),
    )
    return c


@pytest.mark.parametrize("n", [3, 7])
def test_the_float_block_equals_the_numpy_reference_on_random_states(n):
    rng = np.random.default_rng(11 + n)
    for _ in range(200):
        c = _random_case(rng, n)
        block = ContactBlock(c["face"], c["Lambda"], c["beta"], c["K_R"])
        qdot_r, qddot_r, tau_c = block(
            c["J"], c["Jdot"], c["p_tip"], c["q_d"], c["qdot_d"], c["qddot_d"], c["q_hat"],
            c["qdot_hat"], c["qdot_o"], c["pdot_d"], c["pddot_d"], c["phi_d"], c["lambda_d"],
        )  # fmt: skip
        face = c["face"]
        o = OneContact(face.row(c["J"]), face.row(c["Jdot"]))
        delta_p = face.phi(c["p_tip"]) - c["phi_d"]
        pdot = float(o.j @ c["qdot_o"])
        pdot_d, pddot_d = np.array([c["pdot_d"]]), np.array([c["pddot_d"]])  # constraint space, m = 1
        want_qdot_r = reference.qdot_r(
            o, c["qdot_d"], c["q_hat"], c["q_d"], c["Lambda"], pdot_d, c["beta"], delta_p
        )
        want_qddot_r = reference.qddot_r_hat(
            o, c["qddot_d"], c["qdot_hat"], c["qdot_d"], c["q_hat"], c["q_d"], c["Lambda"],
            pddot_d, pdot, pdot_d, c["beta"], delta_p,
        )  # fmt: skip
        want_tau_c = -c["K_R"] * (c["qdot_o"] - want_qdot_r) - o.J_phi.T @ np.array([c["lambda_d"]])
        np.testing.assert_allclose(qdot_r, want_qdot_r, rtol=0, atol=TOL)
        np.testing.assert_allclose(qddot_r, want_qddot_r, rtol=0, atol=TOL)
        np.testing.assert_allclose(tau_c, want_tau_c, rtol=0, atol=TOL)
        assert qdot_r.dtype == qddot_r.dtype == tau_c.dtype == np.float64


@pytest.mark.parametrize("name", ["short", "panda_short", "heavy_short"])
def test_a_step_with_the_float_block_gives_the_reference_torque(name):
    scenario = load_scenario(resolve_scenario_path(name))
    T = scenario.control_period_s
    for robot in scenario.robot_names:
        fast, ref = ControllerObserver(scenario, robot), ControllerObserver(scenario, robot)
        ref.float_contact_block = False
        rng = np.random.default_rng(5)
        k0 = round(2.5 / T)  # lifting, in contact (short's phases)
        for k in range(k0, k0 + 300):
            q = fast.time_parts.q_d[k] + rng.normal(scale=1e-3, size=fast.model.n)
            a, b = fast.step(k * T, q), ref.step(k * T, q)
            assert a.constrained
            np.testing.assert_allclose(a.tau, b.tau, rtol=0, atol=TOL, err_msg=f"{robot} step {k}")
            np.testing.assert_allclose(a.qdot_r, b.qdot_r, rtol=0, atol=TOL, err_msg=f"{robot} step {k}")
            np.testing.assert_allclose(a.q_hat, b.q_hat, rtol=0, atol=TOL, err_msg=f"{robot} step {k}")
