"""``coop report DIR``: figure1.png has the expected size and no blank panel; report.md has the metrics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from coop.analysis import report
from coop.launch.inproc import run_inproc
from coop.results import rundir
from coop.scenario import load_scenario
from coop.scenarios import bundled
from tests.processes import HANG_GUARD_S, cli

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def short_dir(tmp_path_factory):
    """An in-process run of the short scenario (about 4 s)."""
    out = tmp_path_factory.mktemp("report-short")
    run_inproc(load_scenario(bundled("short")), out)
    return out


def _colored(rgb: np.ndarray) -> np.ndarray:
    """Pixels with a clear hue (lines in C0, C1, C2...), not white, grey or black."""
    return (rgb.max(axis=-1) - rgb.min(axis=-1)) > 0.25


def test_figure1_has_the_expected_size_and_ten_non_blank_panels(short_dir, tmp_path):
    import matplotlib.image as mpimg

    scenario = load_scenario(short_dir / rundir.SCENARIO)
    boxes = report.plot_figure1(scenario, rundir.read_truth(short_dir), tmp_path / "f.png")
    img = mpimg.imread(tmp_path / "f.png")[..., :3]
    assert img.shape[:2] == (report.FIG_SIZE_PX[1], report.FIG_SIZE_PX[0]) == (1200, 1500)
    titles = [f"{r}: F_{a} [N]" for r in ("a465", "a255") for a in "xyz"]
    titles += [f"{r}: tracking error ||p - p_d|| [mm]" for r in ("a465", "a255")]
    titles += [f"{r}: observation error qdot_est - qdot [rad/s]" for r in ("a465", "a255")]
    assert sorted(boxes) == sorted(titles)
    for title, (x0, y0, x1, y1) in boxes.items():
        inner = img[y0 + 3 : y1 - 3, x0 + 3 : x1 - 3]
        assert inner.size, title
        assert _colored(inner).sum() > 300, f"panel {title!r} has no data line"
    # the desired force is drawn (black, dashed) in the F_x panels, where it is non-zero
    x0, y0, x1, y1 = boxes["a465: F_x [N]"]
    inner = img[y0 + 3 : y1 - 3, x0 + 3 : x1 - 3]
    assert (inner.max(axis=-1) < 0.15).sum() > 200


def test_report_command_writes_figure_and_metrics_table(short_dir):
    p = cli(
        "report", str(short_dir), timeout=HANG_GUARD_S, env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"}
    )
    assert p.returncode == 0, p.stderr
    assert (short_dir / "figure1.png").stat().st_size > 20_000
    md = (short_dir / "report.md").read_text()
    metrics = rundir.read_metrics(short_dir)
    assert "| scenario | short |" in md and "![Figure 1](figure1.png)" in md
    for name, r in metrics["robots"].items():
        row = next(line for line in md.splitlines() if line.startswith(f"| {name} |"))
        assert f"{r['force_rms_err_N']:.4g}" in row and f"{r['track_rms_mm']:.4g}" in row


def test_report_of_a_directory_that_is_not_a_run_is_one_sentence(tmp_path):
    p = cli("report", str(tmp_path), timeout=HANG_GUARD_S, env={"PYTHONPATH": str(REPO)})
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert "give a run directory" in p.stderr and len(p.stderr.strip().splitlines()) == 1
