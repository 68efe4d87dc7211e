"""`coop run --transport inproc` end to end (coop/cli/, coop/launch/inproc.py, coop/results/):
the run directory of issue 2, section 6, the closed-loop quality on the 6 s short scenario,
determinism, and the command line's error handling.

Two short runs (6 s of sim time each, about 4 s of wall time each); the first also writes
recording.rrd from its truth.npz (about 0.4 s), the second, with --no-dashboard, does not.
Measured on short.toml (in process, lockstep: deterministic): force RMS error 0.399 N (both),
tracking RMS 0.129 mm (a465) / 0.099 mm (a255); the bounds are ~1.25x these, per robot.
"""

import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from coop.cli import main
from coop.results import rundir
from coop.results.metrics import object_metrics, robot_metrics
from coop.scenario import load_scenario
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))
TOP_KEYS = (
    "scenario",
    "transport",
    "mode",
    "velocity",
    "control_period_s",
    "sim_time_s",
    "steps",
    "wall_s",
    "real_time_factor",
    "object_held",
    "object_slip_mm",
    "plant_pid",
    "faults",
    "robots",
)
ROBOT_KEYS = (
    "force_rms_err_N",
    "force_max_err_N",
    "track_rms_mm",
    "track_max_mm",
    "velocity_rms_err_rad_s",
    "torque_max_Nm",
    "pid",
)
#: Arrays of truth.npz (issue 2, section 6) with their trailing shape; N rows each.
ROBOT_ARRAYS = {
    "q": (3,),
    "qdot": (3,),
    "qdot_est": (3,),
    "tau": (3,),
    "force_normal": (),
    "force_desired": (),
    "force_world": (3,),
    "tip_pos": (3,),
    "tip_pos_desired": (3,),
}
OBJECT_ARRAYS = {"object.pos": (3,), "object.quat": (4,)}
#: Closed-loop quality of the short run, per robot: metric -> bound, ~1.25x the measured value
#: (issue 2 asked for 1 N and 1 mm; the product's goals are 0.5 N and 0.5 mm).
QUALITY_MAX = {
    "a465": {
        "force_rms_err_N": 0.50,  # measured 0.3989
        "force_max_err_N": 0.60,  # measured 0.4769
        "track_rms_mm": 0.161,  # measured 0.1288
        "track_max_mm": 0.185,  # measured 0.1481
        "velocity_rms_err_rad_s": 0.00133,
    },  # measured 0.001064
    "a255": {
        "force_rms_err_N": 0.50,  # measured 0.3989
        "force_max_err_N": 0.60,  # measured 0.4769
        "track_rms_mm": 0.124,  # measured 0.0994
        "track_max_mm": 0.142,  # measured 0.1134
        "velocity_rms_err_rad_s": 0.0017,
    },  # measured 0.001355
}
#: The object's slip in the grasp over the short run [mm]: measured 0.001836.
SLIP_MAX_MM = 0.0023


def coop_run(out: Path, *extra: str) -> int:
    return main(
        ["run", "--transport", "inproc", "--scenario", "short", "--out", str(out), "--no-progress", *extra]
    )


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "short"
    assert coop_run(out) == 0
    return out


def test_run_directory_has_the_three_files(run_dir):
    assert {p.name for p in run_dir.iterdir()} >= {rundir.METRICS, rundir.TRUTH, rundir.SCENARIO}


def test_metrics_keys_and_values(run_dir):
    m = rundir.read_metrics(run_dir)
    for key in TOP_KEYS:
        assert key in m, key
    assert (m["scenario"], m["transport"], m["mode"], m["velocity"]) == (
        "short",
        "inproc",
        "lockstep",
        "observer",
    )
    assert m["control_period_s"] == SHORT.control_period_s
    assert m["steps"] == SHORT.n_steps == 6000
    assert m["sim_time_s"] == pytest.approx(SHORT.duration_s, abs=1e-9)
    assert m["wall_s"] > 0 and m["real_time_factor"] == pytest.approx(m["sim_time_s"] / m["wall_s"])
    assert isinstance(m["object_held"], bool)
    assert m["faults"] == []
    assert m["plant_pid"] == os.getpid()  # in process
    assert set(m["robots"]) == set(SHORT.robot_names)
    for name, r in m["robots"].items():
        for key in ROBOT_KEYS:
            assert key in r, (name, key)
        assert r["pid"] == os.getpid()
        for key in ROBOT_KEYS[:-1]:
            assert isinstance(r[key], float) and math.isfinite(r[key]), (name, key)


def test_truth_arrays_one_row_per_control_period(run_dir):
    truth = rundir.read_truth(run_dir)
    N = SHORT.n_steps
    np.testing.assert_allclose(truth["t"], np.arange(N) * SHORT.control_period_s, rtol=0, atol=1e-12)
    expected = {"t": ()} | OBJECT_ARRAYS
    for R in SHORT.robot_names:
        expected |= {f"{R}.{k}": s for k, s in ROBOT_ARRAYS.items()}
    for key, trailing in expected.items():
        assert key in truth, key
        assert truth[key].shape == (N, *trailing), key
        assert np.all(np.isfinite(truth[key])), key
    q = truth["object.quat"]
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-9)


def test_metrics_are_computed_from_truth(run_dir):
    """metrics.json's figures equal coop.results.metrics applied to truth.npz (JSON floats round-trip)."""
    m, truth = rundir.read_metrics(run_dir), rundir.read_truth(run_dir)
    sc = load_scenario(run_dir / rundir.SCENARIO)
    assert object_metrics(sc, truth) == {k: m[k] for k in ("object_held", "object_slip_mm")}
    for name in sc.robot_names:
        recomputed = robot_metrics(sc, truth, name)
        assert recomputed == {k: m["robots"][name][k] for k in recomputed}


def test_scenario_toml_is_the_input(run_dir):
    assert load_scenario(run_dir / rundir.SCENARIO) == SHORT


def test_object_held_force_and_tracking(run_dir):
    m = rundir.read_metrics(run_dir)
    assert m["object_held"] is True
    assert m["object_slip_mm"] < SLIP_MAX_MM, m["object_slip_mm"]
    assert set(m["robots"]) == set(QUALITY_MAX)
    for name, r in m["robots"].items():
        for key, bound in QUALITY_MAX[name].items():
            assert r[key] < bound, (name, key, r[key], bound)
        assert r["torque_clipped"] == 0 and r["torque_rejected"] == 0, name


def test_the_in_process_run_records_every_step(run_dir):
    """`coop run --transport inproc` writes DIR/recording.rrd, as a Zenoh run's dashboard does:
    every control step from truth.npz (the README: "Every run records DIR/recording.rrd")."""
    from tests.integration.test_dashboard_rerun import read_rrd

    rrd = read_rrd(run_dir / "recording.rrd")
    truth = rundir.read_truth(run_dir)
    fx = rrd["/forces/a255/fx/measured"]
    assert fx["rows"] == SHORT.n_steps == len(fx["values"]) and fx["static"] == 1  # the style
    np.testing.assert_allclose(np.array(fx["values"])[:, 0], truth["a255.force_world"][:, 0], atol=1e-9)
    assert rrd["/world/geoms/object"]["rows"] == SHORT.n_steps
    assert rrd["/phase"]["rows"] == 5  # approach, lift, circles, put_down, return


def test_two_runs_are_bit_identical(run_dir, tmp_path):
    """Every array of truth.npz has the same dtype, shape and bytes. (The .npz files themselves
    are zip archives that carry a write time, so their bytes may differ.) The second run, with
    --no-dashboard, writes no recording."""
    assert coop_run(tmp_path / "again", "--no-dashboard") == 0
    assert not (tmp_path / "again" / "recording.rrd").exists()
    a, b = rundir.read_truth(run_dir), rundir.read_truth(tmp_path / "again")
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].dtype == b[key].dtype and a[key].shape == b[key].shape, key
        assert a[key].tobytes() == b[key].tobytes(), key


@pytest.mark.parametrize(
    "args",
    [
        ["--scenario", "no-such-scenario"],
        ["--scenario", "missing.toml"],
        ["--scenario", "short", "--control-period", "-1"],
        ["--scenario", "short", "--control-period", "0.0007"],  # 6 s is not a whole number of periods
    ],
)
def test_cli_errors_exit_2_with_one_line(args, tmp_path, capsys):
    out = tmp_path / "out"
    status = main(["run", "--transport", "inproc", "--out", str(out), "--no-progress", *args])
    err = capsys.readouterr().err
    assert status == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("coop: error: "), err
    assert not out.exists()  # nothing was run


def test_oracle_is_refused_over_the_bus(tmp_path, capsys, monkeypatch):
    """--velocity oracle --transport zenoh must stop with exit status 2 before anything starts.
    A stand-in launcher records whether the distributed runtime would have been started."""
    import sys
    import types

    started = []
    fake = types.ModuleType("coop.launch.launcher")
    fake.run_distributed = lambda *a, **k: started.append(a) or 0
    monkeypatch.setitem(sys.modules, "coop.launch.launcher", fake)
    monkeypatch.setattr("coop.launch.launcher", fake, raising=False)
    status = main(
        [
            "run",
            "--transport",
            "zenoh",
            "--velocity",
            "oracle",
            "--scenario",
            "short",
            "--out",
            str(tmp_path / "out"),
            "--no-progress",
        ]
    )
    err = capsys.readouterr().err
    assert started == []
    assert status == 2 and len(err.strip().splitlines()) == 1


def test_duration_stops_the_run_early(tmp_path, capsys):
    out = tmp_path / "early"
    status = main(
        [
            "run",
            "--transport",
            "inproc",
            "--scenario",
            "short",
            "--duration",
            "1.0",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    assert status == 0, capsys.readouterr().err
    m = rundir.read_metrics(out)
    assert m["steps"] == 1000 and m["sim_time_s"] == pytest.approx(1.0)


def test_the_progress_into_a_pipe_is_lines_and_its_rtf_is_the_runs(tmp_path):
    """`coop run ... 2>log`: stderr is no terminal, so the progress is plain lines (no carriage
    return), at most one per tenth of the run plus one per 5 s of wall time. The real-time
    factor waits for RTF_MIN_WALL_S of wall time, so none shown can exceed the sim time shown
    over that second (over the first steps it once read 30 568 for a run of about 2); and the
    last one, over nearly the whole loop, is the run's own (sim time over the loop's wall time)
    within a factor of 1.5 (wall-clock figures on shared cores: a load that changes in the last
    tenth moves it; measured 2026-12-24 at load 50: first 0.03, run 0.148)."""
    from coop.launch.progress import LINE_EVERY_S, LINE_SHARE, RTF_MIN_WALL_S
    from tests.processes import HANG_GUARD_S, cli

    out = tmp_path / "run"
    p = cli("run", "--transport", "inproc", "--scenario", "short", "--out", str(out), timeout=HANG_GUARD_S)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "\r" not in p.stderr
    m = rundir.read_metrics(out)
    lines = [line for line in p.stderr.splitlines() if " s sim (" in line]
    assert 1 <= len(lines) <= round(1 / LINE_SHARE) + m["loop_wall_s"] / LINE_EVERY_S, p.stderr
    pattern = re.compile(r"  (\d+\.\d)/6 s sim .*, RTF (\d+\.\d+)")
    shown = [(float(g[1]), float(g[2])) for g in map(pattern.fullmatch, lines) if g]  # (t [s], RTF)
    assert shown, p.stderr
    assert all(0 < rtf <= (t + 0.05) / RTF_MIN_WALL_S for t, rtf in shown), shown
    run_rtf = m["sim_time_s"] / m["loop_wall_s"]
    assert run_rtf / 1.5 < shown[-1][1] < 1.5 * run_rtf, (shown, run_rtf)
