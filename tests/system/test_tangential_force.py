"""The desired tangential force (scenario field force.tangential, issue 13): its profile, the
law's feedforward J^T f_td against a hand computation, "zero" bit for bit the paper's law,
and short in-process runs with a 0.5 kg object, two and three fingers.

The run bounds are ~1.25x the measured values (in process, lockstep: deterministic), written
beside each. Each run of the short scenarios takes 4-6 s on an idle core.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest

from agents.controller import ControllerObserver
from agents.law import control_torque, tangential_feedforward
from agents.robot_model import RobotModel
from coop.errors import ConfigError
from coop.launch.inproc import run_inproc
from coop.results.rundir import read_truth
from coop.scenario import (
    TANGENTIAL_FORCES,
    load_scenario,
    scenario_from_dict,
    scenario_to_dict,
    with_overrides,
)
from coop.scenario.tangential_force import GRAVITY_M_S2, TangentialForce, weight_blend, weight_share_N
from coop.scenarios import bundled
from tests.processes import HANG_GUARD_S

#: heavy_short (2 kg, dynamics_share, beta 5), over Zenoh (2026-12-21): measured 0.0315 N
HEAVY_SHORT_MAX_FORCE_RMS_N = 0.04
HEAVY_KG = 0.5  # the heavier box; the short scenario's friction (mu = 1) holds it


@pytest.fixture(scope="module")
def short():
    return load_scenario(bundled("short"))


@pytest.fixture(scope="module")
def three():
    return load_scenario(bundled("three_short"))


def _ws(scenario, **more):
    return with_overrides(scenario, **{"force.tangential": "weight_share", **more})


# --- the scenario field -------------------------------------------------------------------


def test_default_is_zero_and_left_out_of_the_written_file(short):
    assert short.force_tangential == "zero" == TANGENTIAL_FORCES[0]
    assert "tangential" not in scenario_to_dict(short)["force"]
    assert scenario_to_dict(short, full=True)["force"]["tangential"] == "zero"


def test_weight_share_round_trips(short):
    s = _ws(short)
    d = scenario_to_dict(s)
    assert d["force"]["tangential"] == "weight_share"
    assert scenario_from_dict(d) == s


@pytest.mark.parametrize("bad", ["Zero", "weight", "", 0, True, ["zero"]])
def test_unknown_value_is_one_sentence_naming_the_field_and_the_values(bad):
    with open(bundled("short"), "rb") as fh:
        d = tomllib.load(fh)
    d["force"]["tangential"] = bad
    with pytest.raises(ConfigError) as e:
        scenario_from_dict(d)
    assert e.value.field == "force.tangential"
    msg = str(e.value)
    assert all(v in msg for v in TANGENTIAL_FORCES) and msg.count("\n") == 0, msg


# --- the profile f_td(t) --------------------------------------------------------------------


def test_weight_share_profile(short, three):
    P = short.path
    f = TangentialForce(_ws(short), "a465")
    w = 0.1 * GRAVITY_M_S2 / 2  # m g / l, l = 2
    assert weight_share_N(short) == pytest.approx(w, rel=1e-15)
    mid_lift, mid_down = (P.lift_start_s + P.lift_end_s) / 2, (P.put_down_start_s + P.put_down_end_s) / 2
    t = np.array(
        [
            0.0,
            P.lift_start_s,
            mid_lift,
            P.lift_end_s,
            P.circle_start_s,
            P.put_down_start_s,
            mid_down,
            P.put_down_end_s,
            short.duration_s,
        ]
    )
    expect = np.array([0, 0, 0.5, 1, 1, 1, 0.5, 0, 0]) * w
    F = f.values(t)
    assert F.shape == (len(t), 3) and np.all(F[:, :2] == 0)
    np.testing.assert_allclose(F[:, 2], expect, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(f(mid_lift), F[2])
    # continuous, with a continuous first derivative, like every desired signal
    tt = np.arange(0, short.duration_s, 1e-4)
    s = weight_blend(short, tt)
    assert np.max(np.abs(np.diff(s))) < 2e-3 and np.max(np.abs(np.diff(s, 2))) < 1e-6
    # "zero" is zero, and not active (the law is left as it is)
    z = TangentialForce(short, "a255")
    assert not z.active and np.all(z.values(t) == 0)
    # l = 3: each finger's share is m g / 3, the same for every finger
    s3 = _ws(three, object__mass_kg=HEAVY_KG)
    for r in s3.robot_names:
        assert TangentialForce(s3, r)(P.circle_start_s)[2] == pytest.approx(HEAVY_KG * 9.81 / 3, rel=1e-15)


# --- the law's feedforward ------------------------------------------------------------------


def test_feedforward_is_J_transpose_times_the_force_by_hand():
    J = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]])
    f = np.array([0.0, 0.0, 2.0])
    # J^T f = 2 x the last row of J
    np.testing.assert_array_equal(tangential_feedforward(J, f), [14.0, 16.0, 18.0])


def test_law_adds_the_feedforward_and_is_unchanged_without_it():
    model = RobotModel("a465")
    q, v, a, vo = (
        np.array([0.1, 0.5, 1.2]),
        np.array([0.1, -0.2, 0.3]),
        np.array([0.5, 0.1, -0.4]),
        np.zeros(3),
    )
    K_R, lam = np.array([80.0, 80.0, 80.0]), np.array([12.0])
    _, J = model.tip_jacobian(q)
    J_phi = -(np.array([1.0, 0.0, 0.0]) @ J)[None, :]
    tau0 = control_torque(model, q, v, a, vo, K_R, J_phi, lam)
    f = np.array([0.0, 0.0, 2.45])
    tau = control_torque(model, q, v, a, vo, K_R, J_phi, lam, J, f)
    np.testing.assert_array_equal(control_torque(model, q, v, a, vo, K_R, J_phi, lam, J, None), tau0)
    # by hand: J^T (0, 0, w) = w dp_z/dq, by central differences of the tip position
    h = 1e-6
    dz = np.array(
        [(model.tip_position(q + h * e)[2] - model.tip_position(q - h * e)[2]) / (2 * h) for e in np.eye(3)]
    )
    np.testing.assert_allclose(tau - tau0, 2.45 * dz, rtol=0, atol=1e-8)


@pytest.mark.parametrize("robot", ["a465", "a255"])
def test_controller_adds_the_weight_share_in_its_base_frame(short, robot):
    """Same q, same time (mid-circle): the two controllers' torques differ by J^T R_bw f_t.
    The a255's base is turned 180 deg about z, which leaves +z up."""
    heavy = with_overrides(short, object__mass_kg=HEAVY_KG)
    zero, ws, probe = (ControllerObserver(s, robot) for s in (heavy, _ws(heavy), heavy))
    t = 3.5
    q = probe.desired.solve(t, *probe.timeline.path(t)).q_d  # on its path (from the IK seed)
    # the first measurement of each, at rest on the path: every other term of (11) is the same
    d = ws.step(t, q).tau - zero.step(t, q).tau
    _, J = RobotModel(heavy.robot(robot).model).tip_jacobian(q)
    w = HEAVY_KG * 9.81 / 2
    np.testing.assert_allclose(d, J.T @ np.array([0.0, 0.0, w]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(ws.tangential_force(t), [0.0, 0.0, w], atol=1e-12)
    assert zero.tangential_force(t) is None


# --- in-process runs ------------------------------------------------------------------------


def test_zero_is_bit_identical_to_the_field_absent(short, tmp_path):
    """The file has no force.tangential; the same scenario with "zero" written out gives the
    same truth bit for bit (up to the end of the circle, 4 s of the 6)."""
    assert "tangential" not in tomllib.loads(bundled("short").read_text())["force"]
    a = run_inproc(short, tmp_path / "absent", stop_after_s=4.0)
    b = run_inproc(with_overrides(short, **{"force.tangential": "zero"}), tmp_path / "zero", stop_after_s=4.0)
    ta, tb = read_truth(tmp_path / "absent"), read_truth(tmp_path / "zero")
    assert ta.keys() == tb.keys() and [k for k in ta if not np.array_equal(ta[k], tb[k])] == []
    keys = ("force_rms_err_N", "force_max_err_N", "track_rms_mm", "track_max_mm", "velocity_rms_err_rad_s")
    assert all(a["robots"][r][k] == b["robots"][r][k] for r in short.robot_names for k in keys)


#: short, 0.5 kg, weight_share: metric -> bound (~1.25x measured)
HEAVY_WS_MAX = {
    "a465": {
        "force_rms_err_N": 0.16,  # measured 0.125
        "track_rms_mm": 0.037,
    },  # measured 0.029
    "a255": {
        "force_rms_err_N": 0.16,  # measured 0.125
        "track_rms_mm": 0.038,
    },
}  # measured 0.030
#: short, 0.5 kg, zero: the weight leaks into the normal force: measured 2.81 N (both robots),
#: 1.15 N per N of weight share (2.45 N); tracking 0.561 / 0.164 mm.
HEAVY_ZERO_MIN_FORCE_RMS_N = 2.2


@pytest.fixture(scope="module")
def heavy_runs(short, tmp_path_factory):
    heavy = with_overrides(short, object__mass_kg=HEAVY_KG)
    return {
        k: run_inproc(s, tmp_path_factory.mktemp(k))
        for k, s in (("weight_share", _ws(heavy)), ("zero", heavy))
    }


def test_heavy_box_with_weight_share_is_held_within_bounds(heavy_runs):
    m = heavy_runs["weight_share"]
    assert m["object_held"] is True
    assert m["object_slip_mm"] < 0.3  # measured 0.22 (zero: 0.07)
    for name, bounds in HEAVY_WS_MAX.items():
        for key, bound in bounds.items():
            assert m["robots"][name][key] <= bound, (name, key, m["robots"][name][key], bound)


def test_heavy_box_without_weight_share_has_the_larger_force_error(heavy_runs):
    z, w = heavy_runs["zero"], heavy_runs["weight_share"]
    assert z["object_held"] is True
    for name in HEAVY_WS_MAX:
        fz, fw = z["robots"][name]["force_rms_err_N"], w["robots"][name]["force_rms_err_N"]
        assert fz >= HEAVY_ZERO_MIN_FORCE_RMS_N, (name, fz)
        assert fw <= fz / 10, (name, fw, fz)  # measured 0.125 vs 2.81 N: 22x
        assert w["robots"][name]["track_rms_mm"] < z["robots"][name]["track_rms_mm"]


#: three_short (l = 3), 0.5 kg: weight_share bounds (~1.25x measured) and zero's measured errors.
THREE_WS_MAX = {
    "a465": (0.13, 0.20),  # measured 0.106 N, 0.163 mm (zero: 2.12 N, 0.381 mm)
    "a255_left": (0.68, 0.24),  # measured 0.541 N, 0.189 mm (zero: 1.98 N, 0.240 mm)
    "a255_right": (0.73, 0.19),
}  # measured 0.587 N, 0.154 mm (zero: 1.74 N, 0.185 mm)


def test_three_fingers_carry_a_third_each(three, tmp_path):
    """l = 3, 0.5 kg: each finger's share is m g / 3; the run holds the prism, the contact forces
    carry the weight, and every force error is well below the "zero" run's (1.7-2.1 N)."""
    s = _ws(three, object__mass_kg=HEAVY_KG)
    m = run_inproc(s, tmp_path)
    assert m["object_held"] is True
    for name, (force_max, track_max) in THREE_WS_MAX.items():
        r = m["robots"][name]
        assert r["force_rms_err_N"] <= force_max and r["track_rms_mm"] <= track_max, (name, r)
    truth = read_truth(tmp_path)
    t = truth["t"]
    circle = (t >= s.path.circle_start_s) & (t <= s.path.circle_end_s)
    lifts = np.array([truth[f"{r}.force_world"][circle, 2].mean() for r in s.robot_names])
    # each finger lifts about its third: measured 1.62, 1.81, 1.47 N of 1.635 N (the split of a
    # statically indeterminate grasp follows the contacts' compliance, not only the feedforward)
    np.testing.assert_allclose(lifts, HEAVY_KG * 9.81 / 3, rtol=0.2)
    assert lifts.sum() == pytest.approx(HEAVY_KG * 9.81, abs=0.02)
    assert math.isclose(weight_share_N(s), HEAVY_KG * 9.81 / 3, rel_tol=1e-15)


def test_an_agents_own_part_keeps_the_share_of_the_whole_grasp():
    """Over the bus each agent builds its controller from a scenario that holds its own robot
    only (agents.process.own_part): its share must still be m g / l with the run's l, not
    the whole weight (a bug a Zenoh run at 0.5 kg showed: force RMS 2.69 N instead of 0.09 N)."""
    from agents.process import own_part
    from coop.scenario import load_scenario
    from coop.scenario.tangential_force import weight_share_N
    from coop.scenarios import bundled

    for name, l in (("short", 2), ("three_short", 3)):
        sc = load_scenario(bundled(name))
        sc = dataclasses.replace(sc, object=dataclasses.replace(sc.object, mass_kg=0.5))
        for r in sc.robot_names:
            mine = own_part(sc, r)
            assert len(mine.robots) == 1 and mine.finger_count == l
            assert weight_share_N(mine) == weight_share_N(sc) == 0.5 * 9.81 / l


#: The Zenoh runs below: scenario, its --set items, and the bound on each robot's force RMS.
ZENOH_RUNS = {
    # measured 0.125 N (zero: 2.81 N)
    "weight_share 0.5 kg": ("short", ["object.mass_kg=0.5", "force.tangential=weight_share"], 0.16),
    # heavy_short: short with a 2 kg box, dynamics_share and beta 5, through its base
    "heavy_short": ("heavy_short", [], HEAVY_SHORT_MAX_FORCE_RMS_N),
}


@pytest.mark.parametrize("run", ZENOH_RUNS)
def test_the_tangential_feedforward_over_zenoh_is_bit_identical_to_in_process(tmp_path, run):
    """Plant and agents as processes over Zenoh, lockstep, 0.5 kg with weight_share and 2 kg
    with dynamics_share (heavy_short, a scenario with a base: every role reads the run's
    scenario.toml): the same truth as in process, bit for bit (each agent's share from its own
    part, l = 2, and its own copy of the grasp centre's path)."""
    import subprocess
    import sys

    from coop.results import rundir

    scenario, sets, bound = ZENOH_RUNS[run]
    args = ["--scenario", scenario, "--no-dashboard", "--no-progress"]
    for item in sets:
        args += ["--set", item]
    for transport in ("inproc", "zenoh"):
        subprocess.run(
            [
                sys.executable,
                "-m",
                "coop.cli",
                "run",
                "--transport",
                transport,
                *args,
                "--out",
                str(tmp_path / transport),
            ],
            check=True,
            capture_output=True,
            timeout=HANG_GUARD_S,
        )
    a, b = rundir.read_truth(tmp_path / "inproc"), rundir.read_truth(tmp_path / "zenoh")
    assert [k for k in a if not np.array_equal(a[k], b[k], equal_nan=True)] == []
    m = rundir.read_metrics(tmp_path / "zenoh")
    for r in ("a465", "a255"):
        assert m["robots"][r]["force_rms_err_N"] < bound


#: short, 2 kg (studies/mass, 2026-12-21): dynamics_share feeds the box's inertia forward too,
#: at the contact point; weight_share leaves the circle's m R omega^2 / l and the moment of f_td
#: about the fingertip's centre to the loop.
DYNAMICS_2KG_MAX = {"force_rms_err_N": 0.04, "track_rms_mm": 0.041}  # measured 0.032 N, 0.033 / 0.032 mm
WEIGHT_2KG_MIN_FORCE_RMS_N = 0.45  # measured 0.562 N


def test_a_2_kg_box_with_dynamics_share_is_held_with_a_tenth_of_weight_shares_error(short, tmp_path):
    heavy = with_overrides(short, object__mass_kg=2.0)
    runs = {
        mode: run_inproc(with_overrides(heavy, **{"force.tangential": mode}), tmp_path / mode)
        for mode in ("dynamics_share", "weight_share")
    }
    d, w = runs["dynamics_share"], runs["weight_share"]
    assert d["object_held"] is True and w["object_held"] is True
    for name in short.robot_names:
        for key, bound in DYNAMICS_2KG_MAX.items():
            assert d["robots"][name][key] <= bound, (name, key, d["robots"][name][key])
        assert w["robots"][name]["force_rms_err_N"] >= WEIGHT_2KG_MIN_FORCE_RMS_N
        assert d["robots"][name]["force_rms_err_N"] <= w["robots"][name]["force_rms_err_N"] / 10
