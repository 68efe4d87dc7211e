"""`coop run --rosbag` over Zenoh (issue 34): plant and agents as processes, then the bag of the
run directory the plant wrote, read back by mcap (tests/bag_reader.py) and equal to the truth."""

from __future__ import annotations

import numpy as np

from coop.results import rundir
from coop.results.rosbag import BAG_DIR
from tests.bag_reader import bits, read_bag
from tests.processes import coop, finish


def test_run_over_zenoh_with_rosbag_writes_the_bag_of_its_truth(tmp_path):
    out = tmp_path / "run"
    # --timeout 10: on a loaded host a torque can take over the default 1 s, a fault of the run.
    # 1.5 s, not less: a run over in a fraction of a second can end before the launcher's own
    # session reaches the plant ("Unable to connect", exit 2, with or without --rosbag).
    argv = (
        "run",
        "--scenario",
        "short",
        "--duration",
        "1.5",
        "--no-dashboard",
        "--no-progress",
        "--timeout",
        "10",
    )
    code, log = finish(coop(*argv, "--rosbag", "--out", str(out)), 120)
    assert code == 0, log
    assert f"wrote the bag {out / BAG_DIR}" in log
    truth = rundir.read_truth(out)
    bag = read_bag(out / BAG_DIR)
    assert bag.metadata["custom_data"]["coop.rows"] == "1500"  # 1.5 s at 1 kHz
    for r in ("a465", "a255"):
        js = bag.msgs(f"/{r}/joint_states")
        assert len(js) == len(truth["t"]) == 1500
        assert np.array_equal(bits([m.position for m in js]), bits(truth[f"{r}.q"]))
        assert np.array_equal(bits([m.effort for m in js]), bits(truth[f"{r}.tau"]))
