"""dashboards.truth_file: the dashboard's wait for the plant's truth.npz and its checks of it.

A truth.npz older than the dashboard is a previous run's (a reused --out) and is not taken;
the wait ends early once the plant's token is gone; an array of the wrong dtype or shape is
refused before anything reaches Rerun; the rows come back as Columns, torque row k at t_k.
"""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

from coop.results import rundir
from coop.scenario import load_scenario
from coop.scenarios import bundled
from dashboards import truth_file
from dashboards.truth_file import load_columns, wait_for_truth

SHORT = load_scenario(bundled("short"))
JOINTS = {r: 3 for r in SHORT.robot_names}


def _truth(n: int = 5) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(3)
    a = {
        "t": np.arange(n) * 1e-3,
        "object.pos": rng.normal(size=(n, 3)),
        "object.quat": rng.normal(size=(n, 4)),
    }
    for r in SHORT.robot_names:
        for key, w in (
            ("q", 3),
            ("qdot", 3),
            ("qdot_est", 3),
            ("tau", 3),
            ("force_world", 3),
            ("tip_pos", 3),
        ):
            a[f"{r}.{key}"] = rng.normal(size=(n, w))
    return a


def test_a_stale_truth_npz_is_not_taken_and_the_wait_ends_when_the_plant_is_gone(tmp_path):
    rundir.write_truth(tmp_path, _truth())
    old = time.time() - 60
    os.utime(tmp_path / rundir.TRUTH, (old, old))
    start = time.monotonic()
    assert wait_for_truth(tmp_path, time.time() - 1, plant_gone=lambda: True, wait_s=10) is None
    assert time.monotonic() - start < truth_file.GONE_GRACE_S + 1.0  # not the 10 s
    rundir.write_truth(tmp_path, _truth())  # this run's: taken at once
    assert wait_for_truth(tmp_path, time.time() - 1, plant_gone=lambda: False) == tmp_path / rundir.TRUTH


def test_write_truth_leaves_no_temporary_file(tmp_path):
    rundir.write_truth(tmp_path, _truth())
    assert sorted(p.name for p in tmp_path.iterdir()) == [rundir.TRUTH]


def test_truth_npz_is_np_loads_npz_with_every_array_bit_for_bit_and_deflated(tmp_path):
    """write_truth writes np.savez_compressed's layout at zlib level 1: np.load gives every
    array back with its dtype and bits (NaN rows too), one deflated "<name>.npy" entry each."""
    import zipfile

    a = _truth(50)
    a["a465.q_d"] = np.full((50, 3), np.nan)  # a lockstep's missing estimates are NaN rows
    a["flags"] = np.arange(50, dtype=np.int32)
    rundir.write_truth(tmp_path, a)
    with np.load(tmp_path / rundir.TRUTH) as f:
        assert list(f.files) == list(a)
        for name, want in a.items():
            assert f[name].dtype == want.dtype, name
            assert f[name].tobytes() == want.tobytes(), name
    with zipfile.ZipFile(tmp_path / rundir.TRUTH) as zf:
        infos = zf.infolist()
    assert [i.filename for i in infos] == [f"{name}.npy" for name in a]
    assert {i.compress_type for i in infos} == {zipfile.ZIP_DEFLATED}


def test_columns_are_every_row_with_the_torque_at_its_own_step(tmp_path):
    a = _truth(7)
    rundir.write_truth(tmp_path, a)
    c = load_columns(tmp_path / rundir.TRUTH, SHORT, JOINTS)
    r = SHORT.robot_names[0]
    np.testing.assert_array_equal(c.t, a["t"])
    np.testing.assert_array_equal(c.tau_t, a["t"])
    np.testing.assert_array_equal(c.qdot_hat[r], a[f"{r}.qdot_est"])
    assert c.phase == [SHORT.phase_at(t).name for t in a["t"]]


@pytest.mark.parametrize(
    "key, value",
    [
        ("t", np.array([0.0, 0.001, 0.001, 0.003, 0.004])),  # not increasing
        ("object.quat", np.zeros((5, 3))),  # wrong width
        ("a465.q", np.zeros((4, 3))),  # wrong length
        ("a255.tau", np.zeros((5, 3), dtype=np.int64)),  # not floats
        ("a465.tip_pos", None),  # missing
    ],
)
def test_a_malformed_truth_npz_is_refused(tmp_path, key, value):
    a = _truth()
    if value is None:
        del a[key]
    else:
        a[key] = value
    rundir.write_truth(tmp_path, a)
    with pytest.raises(ValueError):
        load_columns(tmp_path / rundir.TRUTH, SHORT, JOINTS)
