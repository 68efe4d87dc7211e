"""``coop report DIR``: the paper's Figure 1 and the metrics table of a run directory.

Reads ``DIR/truth.npz``, ``DIR/metrics.json`` and ``DIR/scenario.toml`` (written by every run)
and writes

- ``DIR/figure1.png`` (FIG_SIZE_PX pixels): the paper's six force panels, F_x, F_y, F_z for
  each robot in the world frame [N], measured (solid: the force the fingertip applies on the
  object) against desired (dashed: lambda_d(t) times the robot's push direction, plus the desired
  tangential force f_td(t) of force.tangential); below them,
  per robot, the fingertip tracking error || tip_pos - tip_pos_desired || [mm] and the
  observation error qdot_est - qdot per joint [rad/s]. Phase boundaries are dotted lines.
- ``DIR/report.md``: the run's figures from metrics.json (run table and per-robot table).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from coop.errors import ConfigError
from coop.results import rundir
from coop.scenario import load_scenario
from coop.scenario.tangential_force import desired_force_world

FIGURE = "figure1.png"
REPORT = "report.md"
#: Size of figure1.png: inches times DPI gives FIG_SIZE_PX = (width, height) [px].
FIG_SIZE_IN = (15.0, 12.0)
DPI = 100
FIG_SIZE_PX = (int(FIG_SIZE_IN[0] * DPI), int(FIG_SIZE_IN[1] * DPI))
AXES = ("x", "y", "z")


def load_run(run_dir: Path):
    """(scenario, truth arrays, metrics) of a run directory; ConfigError if one is missing."""
    run_dir = Path(run_dir)
    for name in (rundir.SCENARIO, "truth.npz", "metrics.json"):
        if not (run_dir / name).is_file():
            raise ConfigError(
                "DIR", str(run_dir), f"give a run directory written by `coop run` (it has no {name})"
            )
    return load_scenario(run_dir / rundir.SCENARIO), rundir.read_truth(run_dir), rundir.read_metrics(run_dir)


def _phase_lines(ax, scenario) -> None:
    for ph in scenario.phases[1:]:
        ax.axvline(ph.start_s, color="0.6", lw=0.6, ls=":")


def plot_figure1(scenario, truth: dict, path: Path) -> dict[str, tuple[int, int, int, int]]:
    """Write the figure (see the module docstring) to ``path``.

    Returns each panel's title -> its plotting area in the PNG, (left, top, right, bottom)
    [px], for checks of the image.
    """
    # Here, not at the top: the headless backend must be chosen before pyplot is imported.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robots = list(scenario.robot_names)
    t = truth["t"]
    fig = plt.figure(figsize=FIG_SIZE_IN, dpi=DPI)
    # Force rows hold one panel per axis, the two error rows one panel per robot: for any number
    # of robots, the grid's columns divide evenly both ways.
    cols = math.lcm(len(AXES), len(robots))
    grid = fig.add_gridspec(len(robots) + 2, cols, hspace=0.55, wspace=0.6 * len(AXES) / cols)
    per_axis, half = cols // len(AXES), cols // len(robots)
    for i, r in enumerate(robots):
        # desired: lambda_d n plus f_td, the desired tangential force (zero in the paper's law)
        f, fd = truth[f"{r}.force_world"], desired_force_world(scenario, r, t, truth[f"{r}.force_desired"])
        for j, a in enumerate(AXES):
            ax = fig.add_subplot(grid[i, per_axis * j : per_axis * (j + 1)])
            ax.plot(t, f[:, j], lw=0.9, color=f"C{i}", label="measured")
            ax.plot(t, fd[:, j], lw=1.1, color="k", ls="--", label="desired")
            _phase_lines(ax, scenario)
            ax.set_title(f"{r}: F_{a} [N]")
            ax.set_xlabel("t [s]")
            if i == 0 and j == 0:
                ax.legend(loc="upper left", fontsize=8)
    for i, r in enumerate(robots):
        e_mm = 1e3 * np.linalg.norm(truth[f"{r}.tip_pos"] - truth[f"{r}.tip_pos_desired"], axis=1)
        ax = fig.add_subplot(grid[len(robots), i * half : (i + 1) * half])
        ax.plot(t, e_mm, lw=0.9, color=f"C{i}")
        _phase_lines(ax, scenario)
        ax.set_title(f"{r}: tracking error ||p - p_d|| [mm]")
        ax.set_xlabel("t [s]")
        ax = fig.add_subplot(grid[len(robots) + 1, i * half : (i + 1) * half])
        v = truth[f"{r}.qdot_est"] - truth[f"{r}.qdot"]
        for k in range(v.shape[1]):
            ax.plot(t, v[:, k], lw=0.8, label=f"joint {k + 1}")
        _phase_lines(ax, scenario)
        ax.set_title(f"{r}: observation error qdot_est - qdot [rad/s]")
        ax.set_xlabel("t [s]")
        ax.legend(loc="upper right", fontsize=7, ncol=3)
    fig.suptitle(
        f"{scenario.name}: contact forces, measured (solid) and desired (dashed); "
        f"tracking and observation errors"
    )
    fig.savefig(Path(path), dpi=DPI)
    width, height = FIG_SIZE_PX
    boxes = {}
    for ax in fig.axes:
        b = ax.get_position()  # figure fraction, origin at the bottom left
        boxes[ax.get_title()] = (
            round(b.x0 * width),
            round((1 - b.y1) * height),
            round(b.x1 * width),
            round((1 - b.y0) * height),
        )
    plt.close(fig)
    return boxes


def _cell(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def metrics_markdown(metrics: dict) -> str:
    """The metrics as two Markdown tables: the run, then one row per robot."""
    lines = [
        f"# Run report: {metrics.get('scenario', '?')}",
        "",
        f"![Figure 1]({FIGURE})",
        "",
        "## Run",
        "",
        "| metric | value |",
        "|---|---|",
    ]
    for k, v in metrics.items():
        if not isinstance(v, (dict, list)):
            lines.append(f"| {k} | {_cell(v)} |")
    robots = metrics.get("robots", {})
    cols = []
    for r in robots.values():
        cols += [k for k, v in r.items() if not isinstance(v, (dict, list)) and k not in cols]
    if robots:
        lines += ["", "## Robots", "", "| robot | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
        for name, r in robots.items():
            lines.append(f"| {name} | " + " | ".join(_cell(r.get(k)) for k in cols) + " |")
    faults = metrics.get("faults") or []
    if faults:
        lines += ["", "## Faults", ""] + [f"- {f}" for f in faults]
    return "\n".join(lines) + "\n"


def write_report(run_dir: Path) -> tuple[Path, Path]:
    """Write figure1.png and report.md into ``run_dir``; returns their paths."""
    scenario, truth, metrics = load_run(run_dir)
    if len(truth["t"]) < 2:
        raise ConfigError("DIR", str(run_dir), "the run has fewer than 2 recorded steps: nothing to plot")
    fig = Path(run_dir) / FIGURE
    plot_figure1(scenario, truth, fig)
    md = Path(run_dir) / REPORT
    md.write_text(metrics_markdown(metrics))
    return fig, md


def cmd_report(args) -> int:
    """Entry point of ``coop report DIR``."""
    fig, md = write_report(Path(args.dir))
    print(f"wrote {fig} and {md}", file=sys.stdout)
    return 0
