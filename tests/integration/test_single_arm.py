"""One arm against a rigid constraint, closed loop: law (11) + observer (13)-(14) converge in force
and in tracking (issue 2, section 4 tests).

The scenario is short.toml cut down to one robot pushing on a 1000 kg box that does not move
(a rigid face), with no lift and no circle (circle_radius 0, circle_top_z on the stand), and a
desired force ramped 0 -> 15 N over 2..3 s, then held at 15 N until the end (5 s of sim time,
about 1.5 s of wall time per robot). The paper's observer gives the velocity.

Measured (in-process lockstep, deterministic): in 4..5 s the force error is at most 0.0491 N
(a465) / 0.0164 N (a255) and the tracking error 0.00197 / 0.00098 mm; at first contact
(2..3 s) the force error reaches 1.83 / 1.52 N. Each bound below is ~1.25x its measured value,
written beside it, per robot.
"""

import numpy as np
import pytest

from agents.node import initial_poses
from coop.launch.inproc import InprocExchange
from coop.scenario import load_scenario, scenario_from_dict, scenario_to_dict
from coop.scenarios import bundled
from plant.loop import PlantLoop

DURATION_S = 5.0
CONTACT_S = 2.0  # constrained from here (the fingertip reaches the face at lift_start_s)
FORCE_N = 15.0
#: Convergence criteria over the last second (4..5 s), per robot:
#: max |force_normal - force_desired| [N]
FORCE_TOL_N = {
    "a465": 0.061,  # measured 0.04909
    "a255": 0.021,
}  # measured 0.01640
#: max |tip_pos - tip_pos_desired| [m]
TRACK_TOL_M = {
    "a465": 2.5e-6,  # measured 1.974e-06
    "a255": 1.22e-6,
}  # measured 0.977e-06
#: max |tip_pos - tip_pos_desired| over the whole run (its largest is in free motion) [m]
TRACK_RUN_TOL_M = {
    "a465": 6.2e-5,  # measured 4.965e-05
    "a255": 5.8e-5,
}  # measured 4.623e-05
#: max |qdot_hat - qdot| at rest against the face [rad/s]
VELOCITY_TOL = {
    "a465": 8.6e-9,  # measured 6.88e-09
    "a255": 1.5e-8,
}  # measured 1.186e-08
#: The rigid face does not move while pushed: max displacement from 1.5 s [m]
OBJECT_STILL_M = {
    "a465": 2.2e-7,  # measured 1.786e-07
    "a255": 4.9e-7,
}  # measured 3.953e-07


def single_arm_scenario(robot: str):
    d = scenario_to_dict(load_scenario(bundled("short")))
    d["name"] = f"single-{robot}"
    d["duration_s"] = DURATION_S
    d["robots"] = [r for r in d["robots"] if r["name"] == robot]
    d["object"]["mass_kg"] = 1000.0
    d["path"].update(
        circle_radius_m=0.0,
        circle_top_z_m=d["object"]["center_on_stand_m"][2],
        put_down_end_s=DURATION_S,
        return_end_s=DURATION_S,
    )
    d["phases"] = [
        {"name": "approach", "start_s": 0.0, "constrained": False},
        {"name": "push", "start_s": CONTACT_S, "constrained": True},
    ]
    d["force"] = {
        "segments": [
            {"kind": "ramp", "start_s": CONTACT_S, "end_s": 3.0, "value_N": 0.0, "slope_N_per_s": FORCE_N},
            {"kind": "ramp", "start_s": 3.0, "end_s": DURATION_S, "value_N": FORCE_N, "slope_N_per_s": 0.0},
        ]
    }
    sc = scenario_from_dict(d)
    assert sc.velocity == "observer"
    return sc


@pytest.fixture(scope="module", params=["a465", "a255"])
def run(request):
    sc = single_arm_scenario(request.param)
    loop = PlantLoop(sc, initial_poses(sc))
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
    assert err[last].max() < FORCE_TOL_N[name], err[last].max()
    # the finger really pushes, and the error shrank from its contact transient
    assert truth[f"{name}.force_normal"][last].min() > FORCE_N - FORCE_TOL_N[name]
    assert err[last].max() < err[(t >= CONTACT_S) & (t < 3.0)].max()
    # no force before contact
    assert np.all(truth[f"{name}.force_normal"][t < CONTACT_S - 0.05] == 0.0)
    assert counters.clipped == 0 and counters.rejected == 0


def test_tracking_error_is_small(run):
    name, sc, truth, _ = run
    t = truth["t"]
    e = np.linalg.norm(truth[f"{name}.tip_pos"] - truth[f"{name}.tip_pos_desired"], axis=1)
    assert e[t >= DURATION_S - 1.0].max() < TRACK_TOL_M[name], e[t >= DURATION_S - 1.0].max()
    assert e.max() < TRACK_RUN_TOL_M[name], e.max()  # and in free motion before it too


def test_observer_converges_and_object_stays(run):
    name, sc, truth, _ = run
    t = truth["t"]
    last = t >= DURATION_S - 1.0
    # at rest against the face the velocity estimate error dies out
    v_err = np.abs(truth[f"{name}.qdot_est"][last] - truth[f"{name}.qdot"][last]).max()
    assert v_err < VELOCITY_TOL[name], v_err
    # the box settles about 0.1 mm into its stand in the first second, then does not move
    pos = truth["object.pos"][t >= CONTACT_S - 0.5]
    moved = np.linalg.norm(pos - pos[0], axis=1).max()
    assert moved < OBJECT_STILL_M[name], moved
