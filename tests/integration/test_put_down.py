"""The put-down is gentle: the object is set on its stand and released without tangential force
spikes, and ends where it started.

One short run in process (6 s of sim time, about 4 s of wall time).

Known failure (xfail, strict): during the circles each 3-joint arm's fingertip sphere turns about
the grasp axis by a fixed angle per circle (the closed loop in joint space has a geometric phase:
-0.059 deg/circle for the A465, -0.118 deg/circle about +x for the A255), and the grip's torsional
friction (object.friction[1]) turns the box with it: -0.114 deg after the short scenario's one
circle, -5.88 deg after the paper's fifty. The tilted box lands on its lower edge before the path
expects and is flattened by the stand against the grip, or by gravity after the release, pivoting
on that edge: on short.toml max |F_y| = 0.30 N at the release and the box ends 0.137 mm off
(0.135 mm in -y); on paper.toml spikes of 5.0 N (F_y) and 8.1 N (F_z) at 74.0-75.0 s and 2.99 mm
off in -y. No change of the put-down path alone removes it: reaching the stand earlier and
holding still while the force ramps out made the paper's spikes larger (7.3-12.5 N in F_y);
see README.md, "Known limitations".
"""

import numpy as np
import pytest

from coop.cli import main
from coop.results import rundir
from coop.scenario import load_scenario
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))
#: Largest |F_y|, |F_z| of any fingertip's contact force from put_down_start_s to the end [N]
#: (tangential: both fingers push along x).
#: Measured: F_y stays within 0.02 N while the flat box is carried down; F_z is each fingertip's
#: share of the 0.98 N weight (0.49-0.51 N) until the stand takes it. Old behaviour: 0.30 N (F_y).
FY_MAX_N = 0.1
FZ_MAX_N = 0.6
#: Largest distance of the object's final position from where it rested before the lift [mm].
#: Old behaviour: 0.137 mm.
OFFSET_MAX_MM = 0.05
#: Only a failed assertion is the known failure: a crash of the run (the fixture raises
#: RuntimeError) or any other exception is reported as a failure, not as the expected one.
KNOWN = pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="the box turns in the grasp during the circles and is "
    "flattened on its edge at the put-down (see the module docstring)",
)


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
    if status != 0:  # not an AssertionError: it must not pass for the known failure
        raise RuntimeError(f"coop run --scenario short exited {status}")
    return dict(np.load(out / rundir.TRUTH))


@KNOWN
def test_no_tangential_force_spike_at_put_down(truth):
    t, P = truth["t"], SHORT.path
    w = t >= P.put_down_start_s
    for R in SHORT.robot_names:
        F = truth[f"{R}.force_world"][w]
        assert np.abs(F[:, 1]).max() < FY_MAX_N, (R, "F_y", np.abs(F[:, 1]).max())
        assert np.abs(F[:, 2]).max() < FZ_MAX_N, (R, "F_z", np.abs(F[:, 2]).max())


@KNOWN
def test_object_ends_where_it_started(truth):
    t, pos = truth["t"], truth["object.pos"]
    rest = pos[np.searchsorted(t, SHORT.path.lift_start_s) - 1]  # settled on the stand, before the grasp
    offset_mm = 1000 * np.linalg.norm(pos[-1] - rest)
    assert offset_mm < OFFSET_MAX_MM, offset_mm
