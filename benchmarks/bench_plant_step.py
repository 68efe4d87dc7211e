"""The plant's share of one control period, hot, in process, piece by piece.

    .venv/bin/python benchmarks/bench_plant_step.py --scenario short
    PYTHONPATH=/path/to/other/tree .venv/bin/python benchmarks/bench_plant_step.py

Runs the scenario in process up to ``--at`` seconds (the fingertips pushing on the held box),
then times each piece of the plant's step on that state: min and median over REPEATS loops of
CALLS calls, in µs per call. The pieces are what :class:`plant.loop.PlantLoop` and the plant's
Zenoh exchange do every period, for every robot together:

    truths          Plant.robot_truths(): the state, forces and sensors of every robot
    measure+state   the encoders and each robot's StateMsg
    state encode    each StateMsg's bytes (the bus's; not in process)
    record          row k of the truth (robot_truth + agent parts, and the object)
    apply           Plant.apply_torques() for every robot
    torque decode   each TorqueMsg from its bytes (the bus's; not in process)
    physics         Plant.step(): MuJoCo's substeps and the warning check (the state moves:
                    the loop runs from a saved MjData each repeat)

Uses only what both the current and older trees export, so two trees can be compared side by
side (``PYTHONPATH`` first on the path). Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import mujoco
import numpy as np

from agents.node import initial_poses
from bus_schema import StateMsg, TorqueMsg
from coop.launch.inproc import InprocExchange
from coop.scenario import load_scenario
from coop.scenarios import resolve_scenario_path
from plant.loop import PlantLoop

CALLS = 3000
REPEATS = 7


def timed(fn, reset=None) -> dict:
    per_call = []
    for _ in range(REPEATS):
        if reset is not None:
            reset()
        start = time.perf_counter()
        for _ in range(CALLS):
            fn()
        per_call.append((time.perf_counter() - start) / CALLS * 1e6)
    return {"min": round(min(per_call), 2), "median": round(statistics.median(per_call), 2)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="short")
    ap.add_argument("--at", type=float, default=3.0, help="time of the timed state [s]")
    args = ap.parse_args()
    sc = load_scenario(resolve_scenario_path(args.scenario))
    loop = PlantLoop(sc, initial_poses(sc))
    exchange = InprocExchange(sc)
    k0 = round(args.at / sc.control_period_s)
    replies: dict = {}

    def keep(states, truths):
        replies.update(exchange(states, truths))
        return replies

    loop.run(keep, steps=k0)
    plant, rec, names = loop.plant, loop.recorder, loop.plant.robot_names
    truths = plant.robot_truths()
    q_meas = {n: loop.encoders[n].measure(truths[n].q) for n in names}
    states = {n: StateMsg._trusted(k0, k0 * sc.control_period_s, q_meas[n], None) for n in names}
    torques = {n: replies[n][0] for n in names}
    payloads = {n: TorqueMsg(seq=k0, tau=torques[n].tau, compute_s=0.0).encode() for n in names}
    n_joints = {n: len(plant.idx.robot_dof[n]) for n in names}
    k = k0 - 1  # a row already recorded: rewriting it changes nothing that is timed

    def measure_and_state():
        for n in names:
            StateMsg._trusted(k, 0.0, loop.encoders[n].measure(truths[n].q), None)

    def record():
        for n in names:
            rec.record_robot_truth(k, n, truths[n], q_meas[n])
            rec.record_robot_agent(k, n, truths[n].tau, None, None)
        rec.record_object(k, *plant.object_pose())

    def apply():
        for n in names:
            plant.apply_torques(n, torques[n].tau)

    saved = mujoco.MjData(plant.model)
    mujoco.mj_copyData(saved, plant.model, plant.data)

    def reset():
        mujoco.mj_copyData(plant.data, plant.model, saved)

    out = {
        "scenario": sc.name,
        "at_s": args.at,
        "truths": timed(plant.robot_truths),
        "measure+state": timed(measure_and_state),
        "state encode": timed(lambda: [states[n].encode() for n in names]),
        "record": timed(record),
        "apply": timed(apply),
        "torque decode": timed(
            lambda: [TorqueMsg.decode(payloads[n], key="k", n=n_joints[n]) for n in names]
        ),
        "physics": timed(plant.step, reset),
    }
    out["sum of mins"] = round(sum(v["min"] for v in out.values() if isinstance(v, dict)), 1)
    assert np.isfinite(plant.data.qpos).all()
    print(json.dumps(out))


if __name__ == "__main__":
    main()
