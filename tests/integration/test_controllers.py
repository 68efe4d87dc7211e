"""Controllers in whole runs, in process: the example of the README ("Adding a controller",
examples/joint_pd.py) by its file path and by its module path, beside the paper's on the other
arm, and each robot's torques those the plant applied.

The torques are checked by replay: each controller, built afresh, is given the run's own
measurements (truth.npz's "R.q_measured", the state the agent got) at each step's time, and
must return truth.npz's "R.tau" (the torque the plant applied over that period) bit for bit.
For the A465 the replay is the paper's ControllerObserver driven directly: the slot gives
its numbers unchanged.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.controller import ControllerObserver
from agents.controller_loader import own_part
from coop.launch.inproc import run_inproc
from coop.results import rundir
from coop.scenario import load_scenario
from examples.joint_pd import JointPD
from tests.processes import HANG_GUARD_S, REPO, cli

EXAMPLE = REPO / "examples" / "joint_pd.toml"


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    """examples/joint_pd.toml in process: the A465 on the paper, the A255 on the example."""
    out = tmp_path_factory.mktemp("joint-pd")
    scenario = load_scenario(EXAMPLE)
    metrics = run_inproc(scenario, out)
    return scenario, metrics, rundir.read_truth(out)


def test_the_scenario_names_the_example_by_its_absolute_file(mixed):
    scenario, _, _ = mixed
    assert [r.controller for r in scenario.robots] == [
        "paper",
        f"{REPO / 'examples' / 'joint_pd.py'}:JointPD",
    ]


def test_a_mixed_grasp_holds_the_box(mixed):
    _, m, _ = mixed
    assert m["object_held"] and m["run_complete"] and m["faults"] == []
    a255, a465 = m["robots"]["a255"], m["robots"]["a465"]
    assert a255["track_max_mm"] < 0.78  # 0.623 measured (2026-12-24): the PD's tracking
    assert a255["track_rms_mm"] < 0.44  # 0.353
    assert a465["track_max_mm"] < 0.20  # 0.156: the paper's, beside it
    assert a255["force_max_err_N"] < 0.79  # 0.630: one box, one force error for both
    assert np.isnan(a255["velocity_rms_err_rad_s"])  # the example records no velocity estimate


def test_the_examples_torques_are_the_ones_the_plant_applied(mixed):
    scenario, _, truth = mixed
    pd = JointPD(own_part(scenario, "a255"), "a255", dict(scenario.robot("a255").controller_options))
    q, tau = truth["a255.q_measured"], truth["a255.tau"]
    replay = np.array([pd.step(t, q[k]) for k, t in enumerate(truth["t"])])
    assert replay.tobytes() == tau.tobytes()
    assert np.abs(tau).max() > 1.0  # it did push: not a run of zeros
    assert np.isnan(truth["a255.qdot_est"]).all() and np.isnan(truth["a255.q_d"]).all()


def test_the_papers_torques_beside_it_are_controller_observers(mixed):
    scenario, _, truth = mixed
    ref = ControllerObserver(own_part(scenario, "a465"), "a465")
    q, tau = truth["a465.q_measured"], truth["a465.tau"]
    for k, t in enumerate(truth["t"]):
        out = ref.step(t, q[k])
        assert out.tau.tobytes() == tau[k].tobytes(), k
        assert out.qdot_hat.tobytes() == truth["a465.qdot_est"][k].tobytes(), k


def test_the_example_by_its_module_path_gives_the_same_run(mixed, tmp_path):
    """``examples.joint_pd:JointPD``, importable with the checkout on PYTHONPATH (as the test
    children have it), and the same options: the same steps bit for bit."""
    _, _, truth = mixed
    p = cli(
        "run", "--scenario", "short", "--transport", "inproc", "--duration", "0.5", "--no-progress",
        "--set", "robots[1].controller=examples.joint_pd:JointPD",
        "--set", "robots[1].controller_options={ kp = 400.0, kd = 10.0 }",
        "--out", str(tmp_path), timeout=HANG_GUARD_S,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    assert load_scenario(tmp_path / rundir.SCENARIO).robots[1].controller == "examples.joint_pd:JointPD"
    part = rundir.read_truth(tmp_path)
    rows = len(part["t"])
    assert rows == 500
    assert [k for k in part if not np.array_equal(part[k], truth[k][:rows], equal_nan=True)] == []
