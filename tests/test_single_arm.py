"""One arm against a rigid constraint, closed loop: law (11) + observer (13)-(14) converge in force
and in tracking (issue 2, section 4 tests).

The scenario is short.toml cut down to one robot pushing on a 1000 kg box that does not move
(a rigid face), with no lift and no circle (circle_radius 0, circle_top_z on the stand), and a
desired force ramped 0 -> 15 N over 2..3 s, then held at 15 N until the end (5 s of sim time,
about 1.5 s of wall time per robot). The paper's observer gives the velocity.

Measured (a465): in 4..5 s the force error is below 0.05 N and the tracking error 0.002 mm;
at first contact (2..3 s) the force error reaches about 1.8 N.
"""


import numpy as np
import pytest

from coop.inproc import InprocExchange
from coop.scenario import load_scenario, scenario_from_dict, scenario_to_dict
from coop.scenarios import bundled
from plant.loop import PlantLoop

DURATION_S = 5.0
CONTACT_S = 2.0  # constrained from here (the fingertip reaches the face at lift_start_s)
FORCE_N = 15.0
#: Convergence criteria over the last second (4..5 s):
FORCE_TOL_N = 0.5  # |force_normal - force_desired|
TRACK_TOL_M = 1e-3  # |tip_pos - tip_pos_desired|
OBJECT_STILL_M = 1e-5  # the rigid face does not move while pushed [m]


def single_arm_scenario(robot: str):
    d = scenario_to_dict(load_scenario(bundled("short")))
    d["name"] = f"single-{robot}"
    d["duration_s"] = DURATION_S
    d["robots"] = [r for r in d["robots"] if r["name"] == robot]
    d["object"]["mass_kg"] = 1000.0
    d["path"].update(circle_radius_m=0.0, circle_top_z_m=d["object"]["center_on_stand_m"][2],
                     put_down_end_s=DURATION_S, return_end_s=DURATION_S)
    d["phases"] = [{"name": "approach", "start_s": 0.0, "constrained": False},
                   {"name": "push", "start_s": CONTACT_S, "constrained": True}]
    d["force"] = {"segments": [
        {"kind": "ramp", "start_s": CONTACT_S, "end_s": 3.0, "value_N": 0.0, "slope_N_per_s": FORCE_N},
        {"kind": "ramp", "start_s": 3.0, "end_s": DURATION_S, "value_N": FORCE_N, "slope_N_per_s": 0.0}]}
    sc = scenario_from_dict(d)
    assert sc.velocity == "observer"
    return sc


@pytest.fixture(scope="module", params=["a465", "a255"])
def run(request):
    sc = single_arm_scenario(request.param)
    loop = PlantLoop(sc)
    loop.run(InprocExchange(sc))
    return request.param, sc, loop.recorder.truth(), loop.plant.counters[request.param]


def test_the_path_is_a_fixed_point_on_the_face(run):
    name, sc, truth, _ = run
    t = truth["t"]
    x_d = truth[f"{name}.tip_pos_desired"][t >= CONTACT_S]
    np.testing.assert_allclose(x_d, x_d[0] + 0 * x_d, atol=1e-15)  # no lift, no circle
    assert truth[f"{name}.force_desired"][-1] == FORCE_N


def test_force_error_converges(run):
    name, sc, truth, counters = run
    t = truth["t"]
    err = np.abs(truth[f"{name}.force_normal"] - truth[f"{name}.force_desired"])
    last = t >= DURATION_S - 1.0
    assert err[last].max() < FORCE_TOL_N
    # the finger really pushes, and the error shrank from its contact transient
    assert truth[f"{name}.force_normal"][last].min() > FORCE_N - FORCE_TOL_N
    assert err[last].max() < err[(t >= CONTACT_S) & (t < 3.0)].max()
    # no force before contact
    assert np.all(truth[f"{name}.force_normal"][t < CONTACT_S - 0.05] == 0.0)
    assert counters.clipped == 0 and counters.rejected == 0


def test_tracking_error_is_small(run):
    name, sc, truth, _ = run
    t = truth["t"]
    e = np.linalg.norm(truth[f"{name}.tip_pos"] - truth[f"{name}.tip_pos_desired"], axis=1)
    assert e[t >= DURATION_S - 1.0].max() < TRACK_TOL_M
    assert e.max() < TRACK_TOL_M  # and in free motion before it too


def test_observer_converges_and_object_stays(run):
    name, sc, truth, _ = run
    t = truth["t"]
    last = t >= DURATION_S - 1.0
    # at rest against the face the velocity estimate error dies out (tol 1e-4 rad/s)
    assert np.abs(truth[f"{name}.qdot_est"][last] - truth[f"{name}.qdot"][last]).max() < 1e-4
    # the box settles about 0.1 mm into its stand in the first second, then does not move
    pos = truth["object.pos"][t >= CONTACT_S - 0.5]
    assert np.linalg.norm(pos - pos[0], axis=1).max() < OBJECT_STILL_M
