"""agents/robot_model.py with a model error (scenario robots[i].model_error): the agent's
RobotModel(name, mass_scale, damping_scale) against the true one.

Closed forms: every body's mass and rotational inertia scale by s with the centres of mass
unchanged, so the spatial inertias scale by s; then g(q) = RNEA(q, 0, 0) scales by s exactly,
H(q) - diag(armature) by s (the rotor armature is a motor property, left alone), and D by the
damping scale. Tolerance 1e-12 N m (about 1e-15 is measured: a few float64 roundings of
torques of order 10 N m).
"""

import numpy as np
import pytest

from agents.robot_model import RobotModel

ROBOTS = ("a465", "a255")
TOL = 1e-12
RNG = np.random.default_rng(0)


def _configurations(model, n=20):
    return [RNG.uniform(model.q_lower, model.q_upper) for _ in range(n)]


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("scale", [0.8, 1.2])
def test_gravity_torque_scales_with_the_masses(name, scale):
    true, agent = RobotModel(name), RobotModel(name, mass_scale=scale)
    zero = np.zeros(true.n)
    for q in _configurations(true):
        g = true.inverse_dynamics(q, zero, zero)
        assert np.max(np.abs(g)) > 1.0  # gravity is really there, so the ratio means something
        np.testing.assert_allclose(agent.inverse_dynamics(q, zero, zero), scale * g, rtol=0, atol=TOL)


@pytest.mark.parametrize("name", ROBOTS)
def test_inertia_scales_except_the_armature(name):
    true, agent = RobotModel(name), RobotModel(name, mass_scale=0.9)
    arm = np.diag(true.model.armature)
    assert np.all(true.model.armature > 0)
    for q in _configurations(true, 5):
        np.testing.assert_allclose(agent.inertia(q) - arm, 0.9 * (true.inertia(q) - arm), rtol=0, atol=TOL)


@pytest.mark.parametrize("name", ROBOTS)
def test_damping_scale_scales_only_the_friction(name):
    true, agent = RobotModel(name), RobotModel(name, damping_scale=2.0)
    np.testing.assert_array_equal(agent.damping, 2.0 * true.damping)
    assert np.all(true.damping > 0)
    q = _configurations(true, 1)[0]
    v, a = np.array([0.3, -0.2, 0.5]), np.array([1.0, 0.5, -2.0])
    # (1): the only difference is (2 - 1) D v
    np.testing.assert_allclose(
        agent.inverse_dynamics(q, v, a) - true.inverse_dynamics(q, v, a), true.damping * v, rtol=0, atol=TOL
    )
    assert np.array_equal(RobotModel(name, damping_scale=0.0).damping, np.zeros(true.n))


def test_the_kinematics_do_not_change():
    true, agent = RobotModel("a465"), RobotModel("a465", mass_scale=1.2, damping_scale=0.5)
    q = np.array([0.2, 0.5, 1.1])
    np.testing.assert_array_equal(agent.tip_position(q), true.tip_position(q))


def test_the_controller_uses_the_scenario_model_error_and_the_plant_does_not():
    from agents.controller import ControllerObserver
    from coop.scenario import load_scenario, with_overrides
    from coop.scenarios import bundled
    from plant.plant import Plant

    short = load_scenario(bundled("short"))
    sc = with_overrides(short, **{"robots[1].model_error.mass_scale": 1.1})
    assert ControllerObserver(sc, "a255").model.mass_scale == 1.1
    assert ControllerObserver(sc, "a465").model.mass_scale == 1.0
    np.testing.assert_array_equal(Plant(sc).model.body_mass, Plant(short).model.body_mass)
