"""Metrics of a run, computed from its recorded truth alone (the arrays of truth.npz).

Windows (from the scenario, so the short test scenario gets its own):
- force: the span of the scenario's ``sine`` force segments (25 <= t <= 65 s in the paper),
  or every instant with a non-zero desired force if there is none;
- tracking and slip: the circles, [circle_start_s, circle_end_s] (20 <= t <= 70 s);
- velocity: t >= 1 s, after the observer's start-up transient.

Definitions, per robot R:
- force error = R.force_normal - R.force_desired [N]; RMS and max of its absolute value;
- tracking error = || R.tip_pos - R.tip_pos_desired || [mm] (3-D, so the fingertip's pressing
  into the rubber-like contact counts); RMS and max;
- force_max_err_run_N: the largest |force error| over every recorded row (the whole run, not
  only the force window) [N]: what a finger that let go of the object reaches (its desired
  force against no contact), wherever in the run that happens;
- track_max_run_mm: the largest tracking error over every recorded row (the whole run, free
  motion included, not only the circles) [mm]; track_diverged_s: the first instant at which the
  tracking error exceeds DIVERGED_MM [s] (None if never): where a loop went unstable, which the
  windowed figures miss when it happens before the circles;
- velocity error = R.qdot_est - R.qdot [rad/s]: sqrt(mean over samples of its squared norm);
- torque_chatter_Nm_s: the torque's rate of change, the backward difference
  (R.tau[k] - R.tau[k-1]) / control_period_s [N m/s], sqrt(mean over samples of its squared
  norm), over the velocity window (t >= 1 s, both samples of a difference in it);
- object_slip_mm: the creep of the object in the grasp: its position relative to the mean of
  the fingertip centres, sampled once per circle at the same phase (t_i + k 2 pi / omega), and
  the largest displacement of those samples from the first. Sampling at one phase removes the
  periodic motion of the sphere centres as the fingertips roll on the faces with the arms'
  changing orientation (about 0.6 mm peak to peak), which is not slip;
- object_held: over [lift_end_s, put_down_start_s] every fingertip pushes (normal force > 0)
  and the object stays off its stand (at least OFF_STAND_M above where it rested).

Loss figures (:func:`loss_metrics`), for runs that may lose the object or stop early:
- run_complete: the truth has every row of the scenario (False: the run stopped, e.g. on a
  simulation error, and every other figure covers only what was recorded);
- object_lost_s: the first instant of the hold window [lift_end_s, put_down_start_s] at which
  object_held's condition fails (a fingertip's normal force <= 0, or the object within
  OFF_STAND_M of its stand) [s]; None if it never does in the recorded rows;
- object_creep_max_mm: the largest displacement, over the hold window, of the object relative
  to the mean of the fingertip centres from its value at lift_end_s [mm]. Unlike object_slip_mm
  it is not sampled at one circle phase, so it includes the fingertips' rolling (about 0.6 mm)
  but also a sudden slip between two circle marks or outside the circles.
"""

from __future__ import annotations

import math

import numpy as np

#: Height above its resting place from which the object counts as off the stand [m].
OFF_STAND_M = 0.002
#: Tracking error from which a loop counts as diverged [mm]: about 50x the paper scenario's
#: largest error in a stable run (0.2-0.3 mm), and a quarter of the box's 40 mm half-width.
DIVERGED_MM = 10.0


def _window(t, lo, hi):
    return (t >= lo - 1e-9) & (t <= hi + 1e-9)


def force_window(scenario, t: np.ndarray, force_desired: np.ndarray) -> np.ndarray:
    sines = [s for s in scenario.force_segments if s.kind == "sine"]
    if sines:
        mask = np.zeros_like(t, dtype=bool)
        for s in sines:
            mask |= _window(t, s.start_s, s.end_s)
        return mask
    return force_desired != 0


def robot_metrics(scenario, truth: dict, name: str) -> dict:
    """Force, tracking, velocity and torque figures of robot ``name`` (see module docstring)."""
    t = truth["t"]
    fd = truth[f"{name}.force_desired"]
    f_err_all = truth[f"{name}.force_normal"] - fd
    f_err = f_err_all[force_window(scenario, t, fd)]
    track = _window(t, scenario.path.circle_start_s, scenario.path.circle_end_s)
    e_all_mm = 1000 * np.linalg.norm(truth[f"{name}.tip_pos"] - truth[f"{name}.tip_pos_desired"], axis=1)
    e_mm = e_all_mm[track]
    diverged = np.flatnonzero(e_all_mm > DIVERGED_MM)
    v_err = (truth[f"{name}.qdot_est"] - truth[f"{name}.qdot"])[t >= 1.0]
    tau_rate = (np.diff(truth[f"{name}.tau"], axis=0) / scenario.control_period_s)[t[:-1] >= 1.0]

    def rms(x):
        return float(np.sqrt(np.mean(np.square(x)))) if x.size else math.nan

    def peak(x):
        return float(np.max(np.abs(x))) if x.size else math.nan

    return {
        "force_rms_err_N": rms(f_err),
        "force_max_err_N": peak(f_err),
        "track_rms_mm": rms(e_mm),
        "track_max_mm": peak(e_mm),
        "velocity_rms_err_rad_s": float(np.sqrt(np.mean(np.sum(v_err**2, axis=1))))
        if v_err.size
        else math.nan,
        "torque_max_Nm": peak(truth[f"{name}.tau"]),
        "torque_chatter_Nm_s": float(np.sqrt(np.mean(np.sum(tau_rate**2, axis=1))))
        if tau_rate.size
        else math.nan,
        "force_max_err_run_N": peak(f_err_all),
        "track_max_run_mm": peak(e_all_mm),
        "track_diverged_s": float(t[diverged[0]]) if diverged.size else None,
    }


def _object_in_grasp(scenario, truth: dict) -> np.ndarray:
    """The object's position relative to the mean of the fingertip centres, per row [m]."""
    return truth["object.pos"] - np.mean([truth[f"{r}.tip_pos"] for r in scenario.robot_names], axis=0)


def _held_rows(scenario, truth: dict) -> tuple[np.ndarray, np.ndarray]:
    """The hold window [lift_end_s, put_down_start_s] and, per row, object_held's condition:
    every fingertip pushes (normal force > 0) and the object is OFF_STAND_M above its rest."""
    t, path = truth["t"], scenario.path
    hold = _window(t, path.lift_end_s, path.put_down_start_s)
    ok = truth["object.pos"][:, 2] > scenario.object.center_on_stand_m[2] + OFF_STAND_M
    for r in scenario.robot_names:
        ok &= truth[f"{r}.force_normal"] > 0
    return hold, ok


def object_metrics(scenario, truth: dict) -> dict:
    """object_held and object_slip_mm (see module docstring)."""
    t = truth["t"]
    path = scenario.path
    rel = _object_in_grasp(scenario, truth)
    period = 2 * np.pi / path.circle_omega_rad_s if path.circle_omega_rad_s > 0 else np.inf
    span = path.circle_end_s - path.circle_start_s
    marks = (
        path.circle_start_s + period * np.arange(int(np.floor(span / period + 1e-9)) + 1)
        if np.isfinite(period)
        else np.array([path.circle_start_s, path.circle_end_s])
    )
    rows = np.searchsorted(t, marks - 1e-9)
    rows = rows[rows < len(t)]
    slip = float(1000 * np.max(np.linalg.norm(rel[rows] - rel[rows[0]], axis=1))) if rows.size else math.nan
    hold, ok = _held_rows(scenario, truth)
    return {"object_held": bool(hold.any() and ok[hold].all()), "object_slip_mm": slip}


def loss_metrics(scenario, truth: dict) -> dict:
    """run_complete, object_lost_s and object_creep_max_mm (see module docstring)."""
    t = truth["t"]
    hold, ok = _held_rows(scenario, truth)
    lost = np.flatnonzero(hold & ~ok)
    rel = _object_in_grasp(scenario, truth)
    creep = np.linalg.norm(rel[hold] - rel[hold][0], axis=1) if hold.any() else np.zeros(0)
    return {
        "run_complete": bool(len(t) == scenario.n_steps),
        "object_lost_s": float(t[lost[0]]) if lost.size else None,
        "object_creep_max_mm": float(1000 * creep.max()) if creep.size else math.nan,
    }
