"""The put-down is gentle: the object is set on its stand and released without tangential force
spikes, and ends where it started.

The short scenario in process (6 s of sim time, about 4 s of wall time), and, marked ``slow``,
the paper's 90 s with ``force.tangential = "weight_share"`` (about 1 min).

What it was (issue 13, item 3): during the circles each 3-joint arm's fingertip sphere spins
about the grasp axis by a fixed angle per circle (the closed loop in joint space has a geometric
phase: the integral of the sphere's world omega_x over a circle is -0.059 deg for the A465 and
-0.118 deg for the A255, while its orientation comes back to within 0.01 deg), and the grip's
torsional friction turns the box by their mean: -0.089 deg per circle, -4.47 deg at 70 s after
the paper's fifty (-0.09 deg after the short scenario's one). The paper's arms cannot control
the fingertip's orientation, and without torsional friction the box spins freely, so the tilt
stays. The tilted box lands on one edge of the stand top 2.3 mm before the path expects. On the
old rubber top (mu = 1) that edge was pinned: the box had to pivot about it, its centre sliding
about 4 mm along the fingertips, and the grip snapped: largest tangential force error over
65-90 s 5.2 N (a465) / 12.9 N (a255) at 74.2-74.5 s with weight_share, 6.9 / 7.6 N with zero.
Now the stand's top is smooth (plant.scene.STAND_FRICTION, mu = 0.1): the edge slides across it
while the grip turns the box flat (1.20 / 1.00 N), and the paper's put-down ends 0.15 mm
above the rest (path.put_down_clearance_m): the box is lowered onto the stand, not into it, so
the fingertips no longer drag it down against the stand at the end (0.45 / 0.45 N).
Tried without effect or worse (same 65-90 s maximum, weight_share): a compliant stand (solref
0.05 s: 13.9 / 16.5 N), condim 4 at the grip (8.5 / 7.9 N), a smaller torsional friction
(0.001 m: 7.2 / 6.5 N; 0.0003 m: 12.6 / 5.7 N, and the box turns more: -5.5 deg), the put-down
ending 2.5 or 3.5 mm above the rest with the rubber top (8.4 / 1.5 N, 2.2 / 2.1 N: the box drops
and flips in the opening grip), the weight share blended out over 71-73.5 s instead of 71-75 s
(8.1 / 9.0 N). With the smooth top, a clearance of 0.3 mm gives 0.50 / 0.51 N (0.52 / 0.54 N
with mu = 0.2) and 0.5 mm 0.92 / 0.92 N (the box drops).
"""

import numpy as np
import pytest

from coop.cli import main
from coop.launch.inproc import run_inproc
from coop.results import rundir
from coop.scenario import load_scenario, with_overrides
from coop.scenario.tangential_force import TangentialForce
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))
#: Largest |F_y|, |F_z| of any fingertip's contact force from put_down_start_s to the end [N]
#: (tangential: both fingers push along x). ~1.25x the measured value, written beside it.
#: F_z is each fingertip's share of the 0.98 N weight until the stand takes it.
#: Before the smooth stand top: 0.184 N (F_y).
FY_MAX_N = 0.042  # measured 0.033 (a255), 0.032 (a465)
FZ_MAX_N = 0.63  # measured 0.505 (a465), 0.504 (a255)
#: Largest distance of the object's final position from where it rested before the lift [mm].
#: Before the smooth stand top: 0.081 mm.
OFFSET_MAX_MM = 0.06  # measured 0.048

#: The paper with weight_share: largest |f - f_t| of the tangential (y, z) components of a
#: fingertip's contact force f against its desired tangential force f_t over 65-90 s [N].
#: Issue 13's goal is 1 N; before: 5.2 N (a465) / 12.9 N (a255).
PAPER_WINDOW_S = (65.0, 90.0)
PAPER_TANGENTIAL_MAX_N = {
    "a465": 0.56,  # measured 0.449 (at 74.07 s, the landing)
    "a255": 0.56,
}  # measured 0.448
#: The box's final offset from its rest before the lift [mm] and its final tilt [deg]
#: (before: 2.16 mm, 3.0 mm in -y on the old physics).
PAPER_OFFSET_MAX_MM = 0.033  # measured 0.026
PAPER_TILT_AT_70_S_DEG = (-5.6, -3.6)  # measured -4.465 about +x: the tilt stays (docstring)
PAPER_TILT_END_MAX_DEG = 0.01  # measured 0.0009: flat on the stand (before: 0.03)


def tangential_error_max(scenario, truth, robot: str, window_s: tuple[float, float]) -> float:
    """max over t in window_s and over y, z of |f - f_t| of ``robot`` [N] (module docstring)."""
    t = truth["t"]
    w = (t >= window_s[0]) & (t <= window_s[1])
    e = truth[f"{robot}.force_world"][w] - TangentialForce(scenario, robot).values(t[w])
    return float(np.abs(e[:, 1:]).max())


def tilt_deg(truth, k: int, rest: int) -> np.ndarray:
    """The object's rotation vector [deg], world frame, at row k relative to row ``rest``."""

    def mul(a, b):
        w1, x1, y1, z1 = a
        w2, x2, y2, z2 = b
        return np.array(
            [
                w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            ]
        )

    q = truth["object.quat"]
    d = mul(q[k], q[rest] * np.array([1.0, -1.0, -1.0, -1.0]))
    d = -d if d[0] < 0 else d
    n = np.linalg.norm(d[1:])
    return np.zeros(3) if n == 0 else np.rad2deg(2 * np.arctan2(n, d[0]) * d[1:] / n)


@pytest.fixture(scope="module")
def truth(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "short"
    status = main(
        [
            "run",
            "--transport",
            "inproc",
            "--scenario",
            "short",
            "--out",
            str(out),
            "--no-progress",
            "--no-dashboard",
        ]
    )
    if status != 0:
        raise RuntimeError(f"coop run --scenario short exited {status}")
    return dict(np.load(out / rundir.TRUTH))


def test_no_tangential_force_spike_at_put_down(truth):
    t, P = truth["t"], SHORT.path
    w = t >= P.put_down_start_s
    for R in SHORT.robot_names:
        F = truth[f"{R}.force_world"][w]
        assert np.abs(F[:, 1]).max() < FY_MAX_N, (R, "F_y", np.abs(F[:, 1]).max())
        assert np.abs(F[:, 2]).max() < FZ_MAX_N, (R, "F_z", np.abs(F[:, 2]).max())


def test_object_ends_where_it_started(truth):
    t, pos = truth["t"], truth["object.pos"]
    rest = pos[np.searchsorted(t, SHORT.path.lift_start_s) - 1]  # settled on the stand, before the grasp
    offset_mm = 1000 * np.linalg.norm(pos[-1] - rest)
    assert offset_mm < OFFSET_MAX_MM, offset_mm


@pytest.fixture(scope="module")
def paper_weight_share(tmp_path_factory):
    scenario = with_overrides(load_scenario(bundled("paper")), **{"force.tangential": "weight_share"})
    out = tmp_path_factory.mktemp("paper_ws")
    metrics = run_inproc(scenario, out)
    return scenario, dict(np.load(out / rundir.TRUTH)), metrics


@pytest.mark.slow
def test_paper_put_down_without_tangential_spike(paper_weight_share):
    scenario, truth, metrics = paper_weight_share
    assert metrics["object_held"] is True and metrics["run_complete"] is True
    for R, bound in PAPER_TANGENTIAL_MAX_N.items():
        e = tangential_error_max(scenario, truth, R, PAPER_WINDOW_S)
        assert e <= bound, (R, e, bound)


@pytest.mark.slow
def test_paper_box_turns_in_the_grasp_but_lands_flat_where_it_started(paper_weight_share):
    scenario, truth, _ = paper_weight_share
    t, pos = truth["t"], truth["object.pos"]
    rest = int(np.searchsorted(t, scenario.path.lift_start_s)) - 1
    tilt_70 = tilt_deg(truth, int(np.searchsorted(t, 70.0)) - 1, rest)[0]
    assert PAPER_TILT_AT_70_S_DEG[0] <= tilt_70 <= PAPER_TILT_AT_70_S_DEG[1], tilt_70
    tilt_end = np.linalg.norm(tilt_deg(truth, len(t) - 1, rest))
    assert tilt_end <= PAPER_TILT_END_MAX_DEG, tilt_end
    offset_mm = 1000 * np.linalg.norm(pos[-1] - pos[rest])
    assert offset_mm <= PAPER_OFFSET_MAX_MM, offset_mm
