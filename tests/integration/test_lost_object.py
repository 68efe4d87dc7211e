"""A run that completes but loses the object exits 3 with one sentence (issue 32, item 2), in
process; tests/system/test_lost_object_zenoh.py has the same over Zenoh.

The box of the short scenario with a sliding friction of 0.01 instead of 1.0 slides out of the
grasp as the lift begins: metrics.json's "object_lost_s" is 2.800 s, the start of the hold
window (lift_end_s), so the run is cut at 2.81 s of sim time.
"""

from __future__ import annotations

import re

import pytest

from coop.results import rundir
from coop.results.outcome import OBJECT_LOST
from tests.processes import HANG_GUARD_S, cli

SLIPPERY = ("--scenario", "short", "--set", "object.friction=[0.01, 0.005, 0.0001]", "--duration", "2.81")
#: The sentence, with its figures left open (they are the run's own, checked against metrics.json).
LOST = (
    r": the run completed but the object was lost at t = (\d+\.\d{3}) s \(a fingertip stopped "
    r"pushing or the object sank to its stand\); largest force error (\d+\.\d{3}) N \((\w+)\), "
    r"largest tracking error (\d+\.\d{3}) mm \((\w+)\); run directory: (.+) \(exit status 3\)"
)


def check_lost(out, stderr: str, prefix: str = "coop") -> None:
    """The lost sentence is in ``stderr`` once, and its figures are metrics.json's."""
    m = rundir.read_metrics(out)
    lines = [line for line in stderr.splitlines() if line.startswith(f"{prefix}: the run completed but")]
    assert len(lines) == 1, stderr[-3000:]
    said = re.fullmatch(re.escape(prefix) + LOST, lines[0])
    assert said is not None, lines[0]
    assert m["run_complete"] is False and m["faults"] == [] and m["object_held"] is False
    assert float(said[1]) == round(m["object_lost_s"], 3) == 2.8
    force = max((r["force_max_err_run_N"], name) for name, r in m["robots"].items())
    track = max((r["track_max_run_mm"], name) for name, r in m["robots"].items())
    assert (float(said[2]), said[3]) == (round(force[0], 3), force[1])
    assert (float(said[4]), said[5]) == (round(track[0], 3), track[1])
    assert said[6] == str(out)


def test_in_process_a_lost_box_exits_3_with_one_sentence(tmp_path):
    out = tmp_path / "run"
    p = cli(
        "run", *SLIPPERY, "--transport", "inproc", "--no-progress", "--out", str(out), timeout=HANG_GUARD_S
    )
    assert p.returncode == OBJECT_LOST, p.stderr[-3000:]
    check_lost(out, p.stderr)
    assert "object held: False" in p.stdout  # the summary as before


def test_in_process_a_held_box_still_exits_0(tmp_path):
    """The same cut of the run with the scenario's friction: held so far, exit 0, no sentence."""
    out = tmp_path / "run"
    p = cli("run", *SLIPPERY[:2], *SLIPPERY[4:], "--transport", "inproc", "--no-progress", "--out", str(out))
    assert p.returncode == 0, p.stderr[-3000:]
    assert rundir.read_metrics(out)["object_lost_s"] is None and "object was lost" not in p.stderr


def test_a_study_takes_a_lost_box_as_a_row_not_an_error():
    """A study's run is coop.launch.inproc.run_inproc, in a Dask task: no exit status. The
    slippery box of the whole short scenario is a row with its metrics, object_held False."""
    from coop.analysis.cluster import run_variant
    from coop.analysis.study import Variant, table_rows
    from coop.scenario import load_scenario
    from coop.scenarios import bundled

    short = load_scenario(bundled("short"))
    variant = Variant("slippery", {"friction": 0.01}, {"object__friction": [0.01, 0.005, 0.0001]})
    result = run_variant(short, variant)
    assert result["error"] is None and result["metrics"]["object_lost_s"] == pytest.approx(2.8, abs=1e-9)
    header, rows = table_rows(short, [variant], [result["metrics"]])
    assert "error" not in header and rows[0][-1] == "False"
