"""The end of a run: metrics.json from the truth arrays, and the run directory written.

Both runners end here: ``coop run --transport inproc`` (:func:`coop.launch.inproc.run_inproc`)
and the plant process of a distributed run (:mod:`plant.process`) write the same files with
the same :func:`finish`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from coop.errors import ConfigError
from coop.results import rundir
from coop.results.metrics import loss_metrics, object_metrics, robot_metrics


def cpu_us_per_step(cpu_s: float | None, steps: int) -> float | None:
    """A role's CPU over the loop [s] per control period [µs]; None if it was not measured.

    Every role divides by the plant's control periods, not by the states it answered
    itself (a real-time agent skips stale ones), so that the roles' entries add up to what
    one period costs the machine.
    """
    if cpu_s is None or steps <= 0:
        return None
    return 1e6 * cpu_s / steps


def summarize(
    scenario,
    truth: dict,
    *,
    transport: str,
    mode: str,
    velocity: str,
    wall_s: float,
    plant_pid: int,
    robot_pids: dict[str, int],
    faults: list,
    extra: dict | None = None,
    compute_s: dict[str, list] | None = None,
    torque_counters: dict | None = None,
) -> dict:
    """metrics.json of a run, computed from its truth arrays (see :mod:`coop.results.metrics`)."""
    steps = int(truth["t"].shape[0])
    sim_time_s = steps * scenario.control_period_s
    metrics = {
        "scenario": scenario.name,
        "transport": transport,
        "mode": mode,
        "velocity": velocity,
        "control_period_s": scenario.control_period_s,
        "sim_time_s": sim_time_s,
        "steps": steps,
        "wall_s": wall_s,
        "real_time_factor": sim_time_s / wall_s if wall_s > 0 else float("nan"),
        **object_metrics(scenario, truth),
        **loss_metrics(scenario, truth),
        "plant_pid": plant_pid,
        "faults": list(faults),
        "robots": {},
    }
    for name in scenario.robot_names:
        r = robot_metrics(scenario, truth, name)
        r["pid"] = robot_pids[name]
        if compute_s and compute_s.get(name):
            c = np.asarray(compute_s[name]) * 1e6
            r["compute_us_p50"] = float(np.percentile(c, 50))
            r["compute_us_p99"] = float(np.percentile(c, 99))
        if torque_counters and name in torque_counters:
            r["torque_clipped"] = torque_counters[name].clipped
            r["torque_rejected"] = torque_counters[name].rejected
        metrics["robots"][name] = r
    metrics.update(extra or {})
    return metrics


def finish(out_dir: Path, scenario, truth: dict, metrics: dict) -> None:
    """Write truth.npz, metrics.json and the resolved scenario.toml into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rundir.write_scenario(out_dir, scenario)
    rundir.write_truth(out_dir, truth)
    rundir.write_metrics(out_dir, metrics)


def stop_steps(scenario, stop_after_s: float | None) -> int:
    """Control steps to run: the whole scenario, or up to ``stop_after_s`` seconds of it."""
    if stop_after_s is None:
        return scenario.n_steps
    if not stop_after_s > 0:
        raise ConfigError("--duration", stop_after_s, "give a positive number of seconds")
    return min(scenario.n_steps, round(stop_after_s / scenario.control_period_s))
