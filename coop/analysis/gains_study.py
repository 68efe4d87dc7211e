"""The numeric part of study ``gains``: what of Theorem 1's conditions (20)-(21) can be computed.

(20) lambda_min(K_R_i) >= mu_1i + 1 + delta_i and (21) k_d_i >= (lambda_max(K_R_i) + omega_i) /
lambda_h_i, with mu_1i >= 0, delta_i > 0 and omega_i > 0 defined in the paper's Appendix B from
bounds that have no closed form here. What can be computed, per robot:

- lambda_h = min over q of lambda_min(H(q)) [kg m^2] (armature included), estimated (a) along the
  desired joint path q_d(t) of the scenario (agents.desired.JointDesired, every SAMPLE_PERIOD_S)
  and (b) over JOINT_SAMPLES configurations drawn uniformly within the joint limits (seed
  SEED), the paper's "for all q" (H does not depend on the first, vertical joint);
- lambda_H = max of lambda_max(H(q)) [kg m^2] on the same samples;
- (20) needs lambda_min(K_R) > 1 [N m s/rad] at least (mu_1 = 0, delta -> 0);
- (21) needs k_d lambda_h > lambda_max(K_R) [N m s] at least (omega -> 0); the margin
  k_d lambda_h - lambda_max(K_R) is what is left for omega_i, and k_d >= lambda_max(K_R) /
  lambda_h [1/s] is the smallest observer gain (21) could allow.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agents.desired import JointDesired
from agents.robot_model import RobotModel
from coop import models
from coop.analysis.tables import write_table
from coop.scenario.task_path import TaskPath

SAMPLE_PERIOD_S = 0.01
JOINT_SAMPLES = 20000
SEED = 0


@dataclass(frozen=True)
class Theorem1Check:
    """The computable parts of (20) and (21) for one robot (K_R diagonal, so its eigenvalues are
    its diagonal entries).

    Attributes:
        lambda_min_K_R, lambda_max_K_R: smallest and largest entry of K_R [N m s/rad].
        k_d: observer gain [1/s]; lambda_h: min over q of lambda_min(H(q)) [kg m^2].
        kd_lambda_h: k_d lambda_h [N m s].
        margin_21: k_d lambda_h - lambda_max(K_R) [N m s], what (21) leaves for omega_i.
        smallest_k_d: lambda_max(K_R) / lambda_h [1/s], the least k_d (21) could allow.
        holds_20: lambda_min(K_R) > 1 (the necessary part of (20): mu_1 = 0, delta -> 0+).
        holds_21: margin_21 > 0 (the necessary part of (21): omega -> 0+).
    """

    lambda_min_K_R: float
    lambda_max_K_R: float
    k_d: float
    lambda_h: float
    kd_lambda_h: float
    margin_21: float
    smallest_k_d: float
    holds_20: bool
    holds_21: bool


def theorem1_check(K_R, k_d: float, lambda_h: float) -> Theorem1Check:
    """(20) and (21), the parts computable without the bounds of Appendix B, for the diagonal of
    K_R [N m s/rad], k_d [1/s] and lambda_h [kg m^2] > 0."""
    K = np.asarray(K_R, dtype=float)
    if lambda_h <= 0:
        raise ValueError(f"lambda_h must be positive (H is positive definite), got {lambda_h}")
    k_min, k_max, kd = float(K.min()), float(K.max()), float(k_d)
    margin = kd * lambda_h - k_max
    return Theorem1Check(
        k_min,
        k_max,
        kd,
        float(lambda_h),
        kd * lambda_h,
        margin,
        k_max / lambda_h,
        bool(k_min > 1.0),
        bool(margin > 0.0),
    )


def path_inertia_eigs(scenario, robot_name: str, period_s: float = SAMPLE_PERIOD_S):
    """t [s] and the min and max eigenvalue of H(q_d(t)) [kg m^2] along the scenario's path."""

    spec = scenario.robot(robot_name)
    robot = RobotModel(spec.model)
    path = TaskPath(scenario, robot_name, models.fingertip_radius_m(spec.model))
    desired = JointDesired(robot, path, spec.R_world_base, spec.base_pos_in_world_m, spec.ik_seed_rad)
    t = np.arange(0.0, scenario.duration_s + 1e-9, period_s)
    eigs = np.array([np.linalg.eigvalsh(robot.inertia(desired(float(ti)).q_d))[[0, -1]] for ti in t])
    return t, eigs[:, 0], eigs[:, 1]


def joint_space_inertia_eigs(model_name: str, n: int = JOINT_SAMPLES, seed: int = SEED):
    """Min and max eigenvalue of H(q) [kg m^2] over n q uniform in the joint limits (seeded)."""

    robot = RobotModel(model_name)
    rng = np.random.default_rng(seed)
    lo, hi = robot.q_lower, robot.q_upper
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    qs = rng.uniform(lo, hi, size=(n, robot.n))
    eigs = np.array([np.linalg.eigvalsh(robot.inertia(q))[[0, -1]] for q in qs])
    return eigs[:, 0], eigs[:, 1]


def gains_rows(scenario) -> tuple[list[str], list[list[str]], dict]:
    """Header, rows and the path eigenvalue series {robot: (t, lam_min, lam_max)}."""
    header = [
        "robot",
        "model",
        "lambda_min(K_R) [N m s/rad]",
        "lambda_max(K_R) [N m s/rad]",
        "k_d [1/s]",
        "lambda_h path [kg m^2]",
        "lambda_H path [kg m^2]",
        "lambda_h joint space [kg m^2]",
        "k_d lambda_h [N m s]",
        "(21) margin k_d lambda_h - lambda_max(K_R) [N m s]",
        "smallest k_d by (21) [1/s]",
        "(20) lambda_min(K_R) > 1",
        "(21) k_d lambda_h > lambda_max(K_R)",
    ]
    rows, series = [], {}
    for spec in scenario.robots:
        t, lmin, lmax = path_inertia_eigs(scenario, spec.name)
        series[spec.name] = (t, lmin, lmax)
        js_min, _ = joint_space_inertia_eigs(spec.model)
        lam_h = min(float(lmin.min()), float(js_min.min()))  # the conservative estimate
        c = theorem1_check(spec.gains.K_R, spec.gains.k_d, lam_h)
        rows.append(
            [
                spec.name,
                spec.model,
                f"{c.lambda_min_K_R:g}",
                f"{c.lambda_max_K_R:g}",
                f"{c.k_d:g}",
                f"{float(lmin.min()):.5f}",
                f"{float(lmax.max()):.5f}",
                f"{float(js_min.min()):.5f}",
                f"{c.kd_lambda_h:.4f}",
                f"{c.margin_21:.3f}",
                f"{c.smallest_k_d:.1f}",
                str(c.holds_20),
                str(c.holds_21),
            ]
        )
    return header, rows, series


def gains_study(scenario, study_dir: Path, figure_link: str | None = None) -> str:
    """Write table.md, table.csv and figure.png of the gains study; returns the Markdown body,
    whose link to the figure is ``figure_link`` (default: STUDY_DIR's parent/name/figure.png)."""
    # Here, not at the top: the headless backend must be chosen before pyplot is imported.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    header, rows, series = gains_rows(scenario)
    md = write_table(Path(study_dir), header, rows)
    fig, axes = plt.subplots(len(series), 1, figsize=(9, 3 * len(series)), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, spec in zip(axes, scenario.robots):
        t, lmin, _ = series[spec.name]
        ax.plot(t, lmin, label="lambda_min(H(q_d(t)))")
        ax.axhline(
            max(spec.gains.K_R) / spec.gains.k_d,
            color="r",
            ls="--",
            label="lambda_max(K_R) / k_d: (21) needs lambda_h above",
        )
        ax.set_ylabel(f"{spec.name} [kg m^2]")
        ax.set_yscale("log")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"Theorem 1, condition (21), along the {scenario.name} path")
    fig.tight_layout()
    fig.savefig(Path(study_dir) / "figure.png", dpi=110)
    plt.close(fig)
    note = (
        "Conditions (20) and (21) of Theorem 1, the computable parts (coop/analysis/gains_study.py): "
        "lambda_h = min lambda_min(H(q)) along the desired joint path (every "
        f"{SAMPLE_PERIOD_S} s) and over {JOINT_SAMPLES} joint configurations uniform in the "
        f"limits (seed {SEED}); k_d lambda_h uses the smaller. (21) holds at best if "
        "k_d lambda_h > lambda_max(K_R) (omega_i > 0 is unknown, so the margin must exceed it). "
        f"Figure: [{Path(study_dir).name}/figure.png]"
        f"({figure_link or f'{Path(study_dir).parent.name}/{Path(study_dir).name}/figure.png'}).\n\n"
    )
    return note + md
