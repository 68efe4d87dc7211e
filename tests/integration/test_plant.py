"""plant/plant.py (and plant/scene.py): torque guarding, instability as an error, contact force sign."""

import mujoco
import numpy as np
import pytest

from agents.controller import initial_joint_positions
from agents.desired import solve_ik
from agents.robot_model import RobotModel
from coop import models
from coop.errors import SimulationError
from coop.scenario import load_scenario
from coop.scenario.task_path import TaskPath
from coop.scenarios import bundled
from plant.plant import Plant

SHORT = load_scenario(bundled("short"))


@pytest.fixture
def plant():
    p = Plant(SHORT)
    for name in p.robot_names:
        p.set_joint_positions(name, initial_joint_positions(SHORT, name))
    return p


def test_scene_matches_the_scenario(plant):
    assert plant.model.opt.timestep == pytest.approx(SHORT.physics_timestep_s, rel=1e-15)
    assert plant.substeps == SHORT.physics_substeps
    for name in plant.robot_names:
        # every robot's actuators are its own three joints, with its file's torque limits
        m = mujoco.MjModel.from_xml_path(str(models.model_path(SHORT.robot(name).model)))
        lo, hi = plant.torque_limits(name)
        np.testing.assert_array_equal(lo, m.actuator_ctrlrange[:, 0])
        np.testing.assert_array_equal(hi, m.actuator_ctrlrange[:, 1])
    plant.step()
    assert plant.time_s == pytest.approx(SHORT.control_period_s, abs=1e-15)
    assert plant.steps == 1


def test_non_finite_torque_is_rejected_and_previous_held(plant):
    name = "a465"
    good = np.array([1.0, -2.0, 3.0])
    np.testing.assert_array_equal(plant.apply_torques(name, good), good)
    for bad in ([np.nan, 0.0, 0.0], [0.0, np.inf, 0.0], [0.0, 0.0, -np.inf], [1.0, 2.0]):
        applied = plant.apply_torques(name, np.array(bad))
        np.testing.assert_array_equal(applied, good)
        np.testing.assert_array_equal(plant.data.ctrl[plant.idx.robot_ctrl[name]], good)
    assert plant.counters[name].rejected == 4
    assert plant.counters[name].clipped == 0
    assert plant.counters["a255"].rejected == 0  # counted per robot
    np.testing.assert_array_equal(plant.robot_truth(name).tau, good)


def test_out_of_range_torque_is_clipped_and_counted(plant):
    name = "a255"
    lo, hi = plant.torque_limits(name)
    applied = plant.apply_torques(name, np.array([1e4, -1e4, 0.5]))
    np.testing.assert_array_equal(applied, [hi[0], lo[1], 0.5])
    np.testing.assert_array_equal(plant.data.ctrl[plant.idx.robot_ctrl[name]], applied)
    assert plant.counters[name].clipped == 1
    assert plant.counters[name].rejected == 0
    plant.apply_torques(name, np.array([0.1, 0.2, 0.3]))  # in range: not counted
    assert plant.counters[name].clipped == 1
    # a rejected torque after a clipped one holds the clipped value, and counts once
    plant.apply_torques(name, np.array([1e4, 0.0, 0.0]))
    np.testing.assert_array_equal(plant.apply_torques(name, np.array([np.nan] * 3)), [hi[0], 0.0, 0.0])
    assert (plant.counters[name].clipped, plant.counters[name].rejected) == (2, 1)


@pytest.fixture
def log_in_tmp(tmp_path, monkeypatch):
    """MuJoCo appends its warnings to ./MUJOCO_LOG.TXT: keep it out of the work tree."""
    monkeypatch.chdir(tmp_path)


def test_huge_velocity_raises_simulation_error(plant, log_in_tmp):
    """qvel = 1e30 makes MuJoCo warn mjWARN_BADQVEL (and reset): the plant raises instead."""
    plant.data.qvel[plant.idx.robot_dof["a465"]] = 1e30
    with pytest.raises(SimulationError) as err:
        plant.step()
    assert "BADQVEL" in err.value.reason
    assert err.value.time_s >= 0.0


def test_huge_control_raises_simulation_error(plant, log_in_tmp):
    """A control of 1e12 N m written past the plant's clipping: mjWARN_BADCTRL -> SimulationError."""
    plant.model.actuator_ctrlrange[:] = [-1e13, 1e13]
    plant.data.ctrl[:] = 1e12
    with pytest.raises(SimulationError) as err:
        plant.step()
    assert "BADCTRL" in err.value.reason


def _press_fingertips(plant, depth=0.002, names=None):
    """Each fingertip (of ``names``, default all) placed ``depth`` [m] into its face by IK."""
    for name in names or plant.robot_names:
        spec = SHORT.robot(name)
        robot = RobotModel(spec.model)
        path = TaskPath(SHORT, name, models.fingertip_radius_m(spec.model))
        push = np.asarray(spec.push_direction_in_world)
        target_world = path(SHORT.path.lift_start_s)[0] + depth * push  # touching + 2 mm
        target_base = spec.R_world_base.T @ (target_world - np.asarray(spec.base_pos_in_world_m))
        q, _ = solve_ik(robot, target_base, initial_joint_positions(SHORT, name))
        plant.set_joint_positions(name, q)
        np.testing.assert_allclose(plant.robot_truth(name).tip_pos, target_world, atol=1e-9)


def test_fingertip_force_is_along_the_push_direction(plant):
    """Each fingertip placed 2 mm into its face (by IK): the contact force it applies on the
    object points along its push direction (+x for the a465, -x for the a255), and is mostly
    normal (tangential part below 5 % of it)."""
    _press_fingertips(plant)
    for name in plant.robot_names:
        push = np.asarray(SHORT.robot(name).push_direction_in_world)
        f = plant.fingertip_force_world(name)
        normal = f @ push
        assert normal > 1.0  # [N]
        assert np.linalg.norm(f - normal * push) < 0.05 * normal


def test_fingertip_force_is_the_sum_over_its_object_contacts_only(plant):
    """fingertip_force_world (MuJoCo's contact sensor, plant.scene.TIP_FORCE_SENSOR) against the
    sum of mj_contactForce, written with numpy masks over every contact MuJoCo reports: only the
    fingertip-object pairs count (rtol 1e-12; short's truth.npz was bit-identical to the
    mj_contactForce loop's). One fingertip presses on the object sunk 1 mm into its stand, so the
    stand's contacts carry force too, and the other fingertip touches nothing: its force is zero
    whatever the others carry. (MuJoCo puts the geom of lower type first: a fingertip sphere
    before a box or a mesh, so every scene here has the fingertip first; the other order is
    kept for other shapes.)"""
    pressing, free = plant.robot_names
    _press_fingertips(plant, names=[pressing])
    m, d = plant.model, plant.data
    d.qpos[plant.idx.object_qpos + 2] -= 0.001  # [m], into the stand
    mujoco.mj_forward(m, d)
    con = d.contact
    g1, g2 = con.geom1[: d.ncon], con.geom2[: d.ncon]
    obj = plant.idx.object_geom
    f_world = np.zeros((d.ncon, 3))
    for i in range(d.ncon):
        f = np.zeros(6)
        mujoco.mj_contactForce(m, d, i, f)
        f_world[i] = con.frame[i].reshape(3, 3).T @ f[:3]  # the force geom1 applies on geom2
    tips = [plant.idx.fingertip_geom[n] for n in plant.robot_names]
    others = ~np.isin(g1, tips) & ~np.isin(g2, tips)
    assert np.linalg.norm(f_world[others].sum(axis=0)) > 1.0  # the stand pushes back [N]
    tip = plant.idx.fingertip_geom[pressing]
    tip_first, obj_first = (g1 == tip) & (g2 == obj), (g1 == obj) & (g2 == tip)
    assert tip_first.any()
    expected = f_world[tip_first].sum(axis=0) - f_world[obj_first].sum(axis=0)
    assert np.linalg.norm(expected) > 1.0  # [N]
    np.testing.assert_allclose(plant.fingertip_force_world(pressing), expected, rtol=1e-12, atol=1e-12)
    assert d.ncon > 0 and not np.isin(plant.idx.fingertip_geom[free], np.r_[g1, g2])
    np.testing.assert_array_equal(plant.fingertip_force_world(free), np.zeros(3))
    # The one-pass reading of every robot (what the loop calls) is the same, bit for bit,
    # and so is every other field of the truth.
    forces, truths = plant.fingertip_forces_world(), plant.robot_truths()
    for name in plant.robot_names:
        np.testing.assert_array_equal(forces[name], plant.fingertip_force_world(name))
        one = plant.robot_truth(name)
        for field in ("q", "qdot", "tau", "force_world", "ft_force_sensor", "tip_pos"):
            np.testing.assert_array_equal(getattr(truths[name], field), getattr(one, field), err_msg=field)
    d.qpos[plant.idx.object_qpos + 2] += 0.002  # the views follow MjData: nothing cached stale
    mujoco.mj_forward(m, d)
    assert plant.object_pose()[0][2] == d.qpos[plant.idx.object_qpos + 2]
    np.testing.assert_array_equal(
        plant.robot_truths()[pressing].tip_pos, d.site_xpos[plant.idx.tip_site[pressing]]
    )


def test_no_force_without_contact(plant):
    # at the initial pose the fingertips are clear of the object
    for name in plant.robot_names:
        np.testing.assert_array_equal(plant.fingertip_force_world(name), np.zeros(3))


def test_joint_positions_are_copies(plant):
    q = plant.joint_positions("a465")
    q[:] = 99.0
    assert not np.any(plant.joint_positions("a465") == 99.0)
    np.testing.assert_allclose(plant.joint_positions("a465"), initial_joint_positions(SHORT, "a465"))


def test_simulation_error_reports_the_time_it_happened(plant, log_in_tmp):
    for _ in range(100):
        plant.step()
    t_before = plant.time_s  # 0.1 s
    plant.data.qvel[plant.idx.robot_dof["a465"]] = 1e30
    with pytest.raises(SimulationError) as err:
        plant.step()
    # within one control period of where it happened
    assert abs(err.value.time_s - t_before) <= SHORT.control_period_s + 1e-12
