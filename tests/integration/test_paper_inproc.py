"""The paper's 90 s experiment in process: the "done when" figures of the science core.

Slow (two full runs, about 1 min each on 2 cores): marked ``slow``. The same two runs are rows
of the studies' tables (velocity "observer, ideal" and "oracle, ideal", delay "T = 1 ms, no
delay", mismatch "exact model", baselines "paper, ideal encoders"): the last test checks those
committed rows against them (coop/analysis/table_check.py; tests/integration/
test_tables_from_code.py checks the others).
The bounds are ~1.25x the measured values (in process, lockstep: deterministic), written beside
each. The values are those of the same runs in the studies (studies/velocity/table.md, rows
"observer, ideal" and "oracle, ideal"; studies/delay/table.md, row T = 1 ms, delay 0, for the
maxima and the object's slip and creep). Issue 2's acceptance bounds were 1 N, 1 mm and 2 mm.
"""

from __future__ import annotations

import numpy as np
import pytest

from coop.analysis import table_check
from coop.launch.inproc import run_inproc
from coop.results import rundir
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import resolve_scenario_path

#: The observer run's figures, per robot: metric -> bound (~1.25x the measured value).
OBSERVER_MAX = {
    "a465": {
        "force_rms_err_N": 0.30,  # measured 0.242
        "force_max_err_N": 0.45,  # measured 0.36
        "track_rms_mm": 0.18,  # measured 0.144
        "track_max_mm": 0.225,
    },  # measured 0.18
    "a255": {
        "force_rms_err_N": 0.30,  # measured 0.242
        "force_max_err_N": 0.45,  # measured 0.36
        "track_rms_mm": 0.22,  # measured 0.174
        "track_max_mm": 0.31,
    },  # measured 0.25
}
#: The object's slip in the grasp over the circles [mm]: measured 0.105.
SLIP_MAX_MM = 0.13
#: Largest creep of the object in the grasp [mm]: measured 0.729.
CREEP_MAX_MM = 0.91
#: Observer force RMS / oracle force RMS, ideal encoders: measured 1.00 (0.242 / 0.242 N, both
#: robots); the bound leaves 5 % (1.25x of a ratio near 1 would allow a 25 % worse observer).
OBSERVER_OVER_ORACLE_MAX = 1.05
#: The put-down (force.tangential = "zero"): largest |F_y|, |F_z| of a fingertip's contact force
#: over 65-90 s [N]: measured 0.511 (both robots; the weight share the grip carries, largest at
#: 65.5 and 69.5 s, in the circles). Before the smooth stand top and put_down_clearance_m:
#: 6.91 / 7.61 N at 74.2 s (tests/integration/test_put_down.py).
PUT_DOWN_TANGENTIAL_MAX_N = 0.64


@pytest.fixture(scope="module")
def paper_runs(tmp_path_factory):
    scenario = load_scenario(resolve_scenario_path("paper"))
    runs = {}
    for velocity in ("observer", "oracle"):
        out = tmp_path_factory.mktemp(velocity)
        runs[velocity] = run_inproc(with_overrides(scenario, velocity=velocity), out)
        runs[velocity]["out_dir"] = out
    return runs


@pytest.mark.slow
def test_paper_observer_meets_force_and_tracking_bounds(paper_runs):
    m = paper_runs["observer"]
    assert m["steps"] == 90_000
    assert m["object_held"] is True
    assert m["object_slip_mm"] <= SLIP_MAX_MM, m["object_slip_mm"]
    assert m["object_creep_max_mm"] <= CREEP_MAX_MM, m["object_creep_max_mm"]
    assert set(m["robots"]) == set(OBSERVER_MAX)
    for name, r in m["robots"].items():
        for key, bound in OBSERVER_MAX[name].items():
            assert r[key] <= bound, (name, key, r[key], bound)


@pytest.mark.slow
def test_paper_observer_force_error_within_5_percent_of_oracle(paper_runs):
    for name in paper_runs["observer"]["robots"]:
        observer = paper_runs["observer"]["robots"][name]["force_rms_err_N"]
        oracle = paper_runs["oracle"]["robots"][name]["force_rms_err_N"]
        assert observer <= OBSERVER_OVER_ORACLE_MAX * oracle, (name, observer, oracle)
        assert oracle <= OBSERVER_MAX[name]["force_rms_err_N"], (name, oracle)  # measured 0.242


@pytest.mark.slow
def test_paper_put_down_has_no_tangential_spike(paper_runs):
    truth = np.load(paper_runs["observer"]["out_dir"] / rundir.TRUTH)
    t = truth["t"]
    w = (t >= 65.0) & (t <= 90.0)
    for name in paper_runs["observer"]["robots"]:
        e = float(np.abs(truth[f"{name}.force_world"][w][:, 1:]).max())  # f_t = 0 with "zero"
        assert e <= PUT_DOWN_TANGENTIAL_MAX_N, (name, e)


@pytest.mark.slow
@pytest.mark.parametrize(
    "key, label, velocity",
    [
        ("velocity", "observer-ideal", "observer"),
        ("velocity", "oracle-ideal", "oracle"),
        ("delay", "T1ms-d0", "observer"),
        ("mismatch", "mass1-damping1", "observer"),
        ("baselines", "paper-ideal-encoders", "observer"),
    ],
)
def test_the_studies_rows_of_these_runs_are_what_they_compute(paper_runs, key, label, velocity):
    """Each committed row equals its run's, to one unit of the table's last digit
    (table_check.differences): a stale table fails here until `coop study` reruns it."""
    spec = table_check.row_spec(key, label)
    paper = load_scenario(resolve_scenario_path("paper"))
    assert spec.run_scenario() == with_overrides(paper, velocity=velocity)  # the row is this run
    row = table_check.row_of(spec, paper_runs[velocity])
    assert table_check.differences(table_check.committed_row(key, row), row.cells) == []
