"""The paper's 90 s experiment in process: the "done when" figures of the science core.

Slow (two full runs, about 1 min each on 2 cores): marked ``slow``.
Thresholds are the issue's acceptance bounds: force RMS error <= 1 N, tracking RMS <= 1 mm,
the object held from the lift to the put-down with <= 2 mm creep over the circles, and the
observer's force error within 1.5x of the oracle's.
"""

from __future__ import annotations

import pytest

from coop.cli import resolve_scenario_path
from coop.experiment import run_inproc
from coop.scenario import load_scenario, with_overrides


@pytest.fixture(scope="module")
def paper_runs(tmp_path_factory):
    scenario = load_scenario(resolve_scenario_path("paper"))
    runs = {}
    for velocity in ("observer", "oracle"):
        out = tmp_path_factory.mktemp(velocity)
        runs[velocity] = run_inproc(with_overrides(scenario, velocity=velocity), out)
    return runs


@pytest.mark.slow
def test_paper_observer_meets_force_and_tracking_bounds(paper_runs):
    m = paper_runs["observer"]
    assert m["steps"] == 90_000
    assert m["object_held"] is True
    assert m["object_slip_mm"] <= 2.0
    for name, r in m["robots"].items():
        assert r["force_rms_err_N"] <= 1.0, name
        assert r["track_rms_mm"] <= 1.0, name


@pytest.mark.slow
def test_paper_observer_force_error_within_1_5x_of_oracle(paper_runs):
    for name in paper_runs["observer"]["robots"]:
        observer = paper_runs["observer"]["robots"][name]["force_rms_err_N"]
        oracle = paper_runs["oracle"]["robots"][name]["force_rms_err_N"]
        assert observer <= 1.5 * oracle, (name, observer, oracle)
