"""One experiment, start to end: run the loop, then write the run directory.

This is what ``coop run --transport inproc`` does. The distributed runtime writes the same
files from the plant process, with the same :func:`finish` (see :mod:`coop.cli`).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from coop import rundir
from coop.errors import ConfigError, SimulationError
from coop.inproc import InprocExchange
from coop.metrics import loss_metrics, object_metrics, robot_metrics
from plant.loop import PlantLoop


def summarize(scenario, truth: dict, *, transport: str, mode: str, velocity: str, wall_s: float,
              plant_pid: int, robot_pids: dict[str, int], faults: list, extra: dict | None = None,
              compute_s: dict[str, list] | None = None, torque_counters: dict | None = None) -> dict:
    """metrics.json of a run, computed from its truth arrays (see :mod:`coop.metrics`)."""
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


def run_inproc(scenario, out_dir: Path, progress=None, stop_after_s: float | None = None) -> dict:
    """The scenario with plant and agents in this process; returns metrics.json's dict."""
    steps = stop_steps(scenario, stop_after_s)
    start = time.perf_counter()
    loop = PlantLoop(scenario)
    exchange = InprocExchange(scenario)
    faults: list = []
    try:
        loop.run(exchange, progress=progress, steps=steps)
    except SimulationError as error:
        # Recorded in metrics.json (written below with the rows up to the failure), then raised.
        from bus_schema import keys
        from coop.faults import fault_record

        faults.append(fault_record(keys.PLANT_ROLE, "simulation", error.time_s, str(error),
                                   step=int(error.time_s / scenario.control_period_s + 1e-9)))
        raise
    finally:
        truth = loop.recorder.truth()
        wall_s = time.perf_counter() - start
        pid = os.getpid()
        metrics = summarize(scenario, truth, transport="inproc", mode="lockstep",
                            velocity=exchange.velocity, wall_s=wall_s, plant_pid=pid,
                            robot_pids={n: pid for n in scenario.robot_names}, faults=faults,
                            compute_s=loop.compute_s, torque_counters=loop.plant.counters,
                            extra={"loop_wall_s": loop.wall_s})
        finish(out_dir, scenario, truth, metrics)
    return metrics
